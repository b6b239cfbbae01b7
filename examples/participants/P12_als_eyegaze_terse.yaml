# Late-stage ALS typing by eye gaze: terse imperatives, no punctuation.
user_id: P12
background:
  diagnosis: ALS, late stage, non-verbal
  age: 62
  mobility_aid: tilt-in-space power wheelchair
  input_methods: [eye gaze]
feedback:
  - text: slow down near me. tell me more. keep more distance
