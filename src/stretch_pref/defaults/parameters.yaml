# The default interaction parameters P. Levels are ordered low to high. safe_level is what the
# robot uses when nothing valid says otherwise (a missing variable, no policy, a stale one).
- name: movement_speed
  description: How fast the base drives and the arm and lift move.
  levels: [low, medium, high]
  default: medium
  safe_level: low
- name: notification_frequency
  description: How often the robot says what it is doing.
  levels: [low, medium, high]
  default: medium
  safe_level: high
- name: standoff_distance
  description: How far from the user the robot stops to hand over or place an object.
  levels: [low, medium, high]
  default: medium
  safe_level: high
