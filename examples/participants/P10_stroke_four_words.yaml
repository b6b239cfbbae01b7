# Four words: a global, strong complaint.
user_id: P10
background:
  diagnosis: Left hemisphere stroke with right hemiparesis and mild aphasia
  input_methods: [speech]
feedback:
  - text: Way too fast everywhere.
