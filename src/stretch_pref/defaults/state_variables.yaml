# The observable state vocabulary: the only things a decision tree may test. The simulator
# publishes every one of them on /stretch/task_state.
- name: task_phase
  type: enum
  values_from_task: true
  description: The current task phase.
- name: carrying_object
  type: bool
  description: An object is in the gripper.
- name: object_name
  type: enum
  values: [none, plate, cup, bowl, utensils]
  description: The object being handled.
- name: approaching_user
  type: bool
  description: The base is moving toward the user and is within 2.0 m.
- name: user_side
  type: enum
  values: [front, left, right, behind]
  description: Where the robot is, in the user's own frame.
- name: distance_to_user_m
  type: float
  min: 0.0
  max: 20.0
  unit: m
  description: Gap between the robot's base footprint and the user with the wheelchair (nearest points).
- name: arm_extended
  type: bool
  description: The telescoping arm is out more than 0.10 m.
- name: base_moving
  type: bool
  description: Base speed above 0.01 m/s.
- name: in_user_view
  type: bool
  description: The robot is within the user's +-60 degree field of view.
