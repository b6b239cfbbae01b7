# Parameters of the stretch_pref node graph (graph.sh passes this to every node).
# `/**:` applies to every node; a block named after a node applies to it alone.
# YAML 1.1 trap: quote y / n / yes / no / on / off when you mean strings.
/**:
  ros__parameters:
    use_sim_time: true

stretch_sim:
  ros__parameters:
    use_sim_time: false   # it publishes /clock

feedback_intake:
  ros__parameters:
    n_candidates: 10
    idle_submit_s: 0.0

recorder:
  ros__parameters:
    compression: zstd   # LLM prompts compress well (a demo bag shrinks several times)
