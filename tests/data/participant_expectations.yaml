# Expected levels of the example participants (examples/participants/*.yaml), keyed by user_id.
# Each case: a full state of the default vocabulary and the levels the policy must give there.
P01:
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: low, notification_frequency: medium, standoff_distance: medium}
- state: {task_phase: approach_user, carrying_object: true, object_name: plate, approaching_user: true, user_side: front, distance_to_user_m: 0.8, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: low}
- state: {task_phase: approach_user, carrying_object: true, object_name: plate, approaching_user: true, user_side: front, distance_to_user_m: 1.6, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium}
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, standoff_distance: medium}
- state: {task_phase: retreat, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 0.9, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: low}
P02:
- state: {task_phase: approach_user, carrying_object: true, object_name: plate, approaching_user: true, user_side: right, distance_to_user_m: 1.2, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {standoff_distance: high, notification_frequency: high, movement_speed: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {standoff_distance: high}
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {standoff_distance: medium, notification_frequency: high, movement_speed: medium}
P03:
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: left, distance_to_user_m: 1.5, arm_extended: false, base_moving: true, in_user_view: false}
  expect: {movement_speed: low, notification_frequency: high}
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: right, distance_to_user_m: 1.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, notification_frequency: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: low, standoff_distance: medium}
P04:
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: high}
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: front, distance_to_user_m: 1.2, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium}
- state: {task_phase: return_home, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 2.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: high, notification_frequency: medium, standoff_distance: medium}
P05:
- state: {task_phase: grasp_object, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: low}
- state: {task_phase: transport_object, carrying_object: true, object_name: cup, approaching_user: false, user_side: front, distance_to_user_m: 2.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {notification_frequency: high, movement_speed: medium}
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: front, distance_to_user_m: 1.4, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {notification_frequency: high, movement_speed: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {notification_frequency: medium, standoff_distance: medium}
P06:
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: medium, notification_frequency: medium, standoff_distance: medium}
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: front, distance_to_user_m: 1.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, notification_frequency: medium, standoff_distance: medium}
P07:
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 3.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, notification_frequency: medium, standoff_distance: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: medium}
P08:
- state: {task_phase: place_object, carrying_object: true, object_name: cup, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: medium, standoff_distance: high}
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: front, distance_to_user_m: 1.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, standoff_distance: medium, notification_frequency: medium}
P09:
- state: {task_phase: approach_user, carrying_object: false, object_name: none, approaching_user: true, user_side: front, distance_to_user_m: 1.2, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: low, standoff_distance: high, notification_frequency: medium}
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, standoff_distance: high}
P10:
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 3.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: low, notification_frequency: medium, standoff_distance: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: low}
P11:
- state: {task_phase: approach_user, carrying_object: true, object_name: bowl, approaching_user: true, user_side: front, distance_to_user_m: 1.2, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: low, notification_frequency: high, standoff_distance: medium}
- state: {task_phase: transport_object, carrying_object: true, object_name: bowl, approaching_user: false, user_side: front, distance_to_user_m: 2.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {notification_frequency: low, movement_speed: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: bowl, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {standoff_distance: high, notification_frequency: medium}
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, notification_frequency: medium, standoff_distance: medium}
P12:
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {movement_speed: low, notification_frequency: high, standoff_distance: high}
- state: {task_phase: navigate_to_counter, carrying_object: false, object_name: none, approaching_user: false, user_side: front, distance_to_user_m: 4.0, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium, notification_frequency: high, standoff_distance: high}
P13:
- state: {task_phase: transport_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 2.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {notification_frequency: low}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {notification_frequency: medium, movement_speed: medium}
P14:
- state: {task_phase: transport_object, carrying_object: true, object_name: cup, approaching_user: false, user_side: front, distance_to_user_m: 2.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: low}
- state: {task_phase: transport_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 2.5, arm_extended: false, base_moving: true, in_user_view: true}
  expect: {movement_speed: medium}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: right, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {standoff_distance: high}
- state: {task_phase: place_object, carrying_object: true, object_name: plate, approaching_user: false, user_side: front, distance_to_user_m: 0.6, arm_extended: true, base_moving: false, in_user_view: true}
  expect: {standoff_distance: medium}
