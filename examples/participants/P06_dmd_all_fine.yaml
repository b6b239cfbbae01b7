# Duchenne muscular dystrophy: everything was fine, nothing to change.
user_id: P06
background:
  diagnosis: Duchenne muscular dystrophy
  age: 22
  mobility_aid: power wheelchair
  input_methods: [speech]
feedback:
  - text: Everything was perfect, honestly I wouldn't change anything. The speed, the distance, the talking, all good.
