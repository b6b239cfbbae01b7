# The default task T: meal preparation, pick and place, the user seated in a wheelchair at a table.
id: meal_preparation
description: >-
  The robot fetches an object (plate, cup or bowl) from the kitchen counter and places it on the
  table in front of a user seated in a wheelchair, then goes back to its home position.
phases:
  - id: navigate_to_counter
    description: The robot drives from its home position to the kitchen counter.
  - id: grasp_object
    description: At the counter the robot raises its lift, extends its arm and closes the gripper on the object.
  - id: transport_object
    description: Carrying the object, the robot drives across the kitchen towards the user's table.
  - id: approach_user
    description: The robot comes toward the user and stops at the standoff distance.
  - id: place_object
    description: The robot extends its arm and sets the object down on the user's table.
  - id: retreat
    description: The robot retracts its arm and backs away from the user.
  - id: return_home
    description: The robot drives back to its home position.
