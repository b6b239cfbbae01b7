# Brain injury: slower with a cup (spills), way too close on the right side.
user_id: P14
background:
  diagnosis: Traumatic brain injury with left hemiparesis
  age: 27
  mobility_aid: power wheelchair
  input_methods: [speech]
  notes: Gets anxious about spills on his lap.
feedback:
  - text: >-
      With the cup it should go slower because I worry about hot coffee spilling on me. On my
      right side it stopped way too close.
