# Physical meaning of every interaction-parameter level (DESIGN.md), read by the simulator,
# the stretch_sim node and the policy executor (to publish the physical values in force).
# The envelope block is the safety envelope: it clamps whatever a level or a policy asks for,
# so editing a level here can never take the robot outside it.
movement_speed:
  low:    {base_speed_mps: 0.10, base_turn_rate_rps: 0.35, arm_speed_mps: 0.04, lift_speed_mps: 0.04}
  medium: {base_speed_mps: 0.20, base_turn_rate_rps: 0.60, arm_speed_mps: 0.08, lift_speed_mps: 0.08}
  high:   {base_speed_mps: 0.30, base_turn_rate_rps: 0.90, arm_speed_mps: 0.12, lift_speed_mps: 0.12}
standoff_distance:
  low:    {standoff_m: 0.35}
  medium: {standoff_m: 0.60}
  high:   {standoff_m: 0.90}
notification_frequency:
  # low: task start and end only; medium: also every phase start; high: also before every
  # arm or base motion, and every periodic_s while moving within periodic_within_m of the user.
  low:
    events: [task_start, task_end]
  medium:
    events: [task_start, task_end, phase_start]
  high:
    events: [task_start, task_end, phase_start, before_motion, periodic]
    periodic_s: 5.0
    periodic_within_m: 1.5
    # Pause after a before-motion announcement, so it is heard before the motion starts.
    announce_pause_s: 0.5
envelope:
  max_base_speed_mps: 0.30
  max_base_turn_rate_rps: 0.90
  max_arm_speed_mps: 0.12
  max_lift_speed_mps: 0.12
  # Within near_user_m of the user (footprint gap) the base never exceeds near_user_base_speed_mps,
  # and it turns no faster than makes its footprint's farthest corner exceed that speed.
  near_user_m: 1.0
  near_user_base_speed_mps: 0.15
  # The braking curve reaches the near-user speed this much before near_user_m (one control
  # period of travel and the velocity servo's lag), so the speed is already down at the line.
  near_user_margin_m: 0.03
  # The base footprint never comes closer to the user with the wheelchair than this.
  min_standoff_m: 0.25
  # Braking deceleration the envelope assumes when it caps the closing speed near min_standoff_m.
  brake_decel_mps2: 0.5
