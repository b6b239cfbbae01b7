# Parameters of the stretch_pref node graph (graph.sh passes this to every node).
# `/**:` applies to every node; a block named after a node applies to it alone.
# YAML 1.1 trap: quote y / n / yes / no / on / off when you mean strings.
/**:
  ros__parameters:
    use_sim_time: true

stretch_sim:
  ros__parameters:
    use_sim_time: false   # it publishes /clock
    # Interaction parameters older than this (sim seconds) are stale: safe levels. With
    # task states at 10 Hz an answer normally comes within one state (0.1 s).
    params_timeout_s: 0.5

feedback_intake:
  ros__parameters:
    n_candidates: 10
    idle_submit_s: 0.0

recorder:
  ros__parameters:
    compression: zstd   # LLM prompts compress well (a demo bag shrinks several times)
