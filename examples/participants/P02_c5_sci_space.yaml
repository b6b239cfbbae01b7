# Demo participant 2: C5 spinal cord injury; wants room around the wheelchair and warnings.
user_id: P02
background:
  diagnosis: C5 incomplete spinal cord injury (tetraplegia)
  age: 34
  mobility_aid: power wheelchair with a lap tray
  input_methods: [sip-and-puff, speech]
  notes: Limited shoulder movement, no hand function. Protective of the joystick on the right armrest.
feedback:
  - phase: approach_user
    text: >-
      When it came toward me it got really close to my chair, I want it to keep more distance,
      especially on my right where my joystick is.
  - phase: place_object
    text: Setting the plate down it was a bit in my face. I'd like it to stop further away.
  - text: >-
      I also didn't know what it was doing half the time. It should tell me before it moves.
      The speed was fine.
