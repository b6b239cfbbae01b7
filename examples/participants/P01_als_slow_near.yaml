# Demo participant 1: ALS, speech input; wants the robot slow whenever it is near.
user_id: P01
background:
  diagnosis: Amyotrophic lateral sclerosis (ALS), bulbar and limb onset
  age: 58
  mobility_aid: power wheelchair with head array
  input_methods: [speech, eye gaze]
  notes: >-
    Weak neck and arms; cannot move out of the way if something comes at her. Tires quickly
    in the afternoon. Her husband usually sets the table for her.
feedback:
  - text: >-
      Overall it was okay, but it was way too fast when it got close to me. I can't move out of
      the way, so when it rushes up to my chair it scares me. In the kitchen it can go at the
      speed it did, that part was fine.
  - phase: place_object
    text: I liked that it told me what it was doing before it put the plate down.
  - phase: retreat
    text: Going back it was fine.
