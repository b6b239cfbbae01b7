# C6 SCI with mild dysarthria: the ASR transcript carries slips and misspellings.
user_id: P09
background:
  diagnosis: C6 spinal cord injury with mild dysarthria
  age: 51
  mobility_aid: power wheelchair
  input_methods: [speech recognition]
feedback:
  - text: >-
      it was to fast when it came towards me. its to close to my chair to, the distence was
      not good. the notifcations were fine
