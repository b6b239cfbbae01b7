# Parkinson's: less talking in general, but not when the robot is near.
user_id: P13
background:
  diagnosis: Parkinson's disease with tremor and freezing
  age: 71
  mobility_aid: power wheelchair
  input_methods: [speech]
  notes: Easily overwhelmed by noise; hearing aids in both ears.
feedback:
  - text: >-
      The robot talked too much, constantly announcing every little thing. I just want it
      quieter, unless it's close to me.
