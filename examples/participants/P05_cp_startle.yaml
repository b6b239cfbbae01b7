# Cerebral palsy with a strong startle reflex: warnings before every move, gentle motion.
user_id: P05
background:
  diagnosis: Spastic quadriplegic cerebral palsy
  age: 29
  mobility_aid: power wheelchair with tilt
  input_methods: [speech, switch]
  notes: Strong startle reflex; sudden movements set off spasms in his arms.
feedback:
  - phase: grasp_object
    text: The arm shot out super fast and I jumped.
  - phase: transport_object
    text: It didn't say anything while it was driving, I had no idea where it was going.
  - phase: approach_user
    text: Approaching was ok, not too fast.
