# A long, tagged narrative (about 230 words) with contrasts, hedges and phase references.
user_id: P11
background:
  diagnosis: Brainstem stroke with right hemiparesis
  age: 63
  mobility_aid: power wheelchair
  input_methods: [speech]
  notes: >-
    Used to cook every evening for her family; now her son prepares meals. Values doing
    things at her own pace and knowing what is going on around her.
feedback:
  - phase: navigate_to_counter
    text: >-
      So at the start it went off to the kitchen and honestly that was fine, I don't mind it
      moving quickly over there, it's far from me and it's not in my way. I could see it the
      whole time.
  - phase: grasp_object
    text: >-
      Picking up the bowl was okay. I guess it could even be a little quicker there, I was
      waiting a while, but it's not a big problem.
  - phase: transport_object
    text: >-
      Bringing the bowl over, it talked a lot, it kept announcing every little thing it was
      doing and that got annoying after a while. I know it's carrying my bowl, I don't need to
      hear it every few seconds.
  - phase: approach_user
    text: >-
      Now when it came toward me, that was a different story. It was too fast for me and I got
      nervous, because I can't really move my right side to protect myself. I'd want it much
      slower when it comes up to me, and I want it to tell me it's coming, that's the one time
      I do want the talking.
  - phase: place_object
    text: >-
      Putting the bowl down it stopped pretty close to me, a bit too close, I'd prefer a little
      more room.
  - phase: retreat
    text: >-
      When it backed away after putting the bowl down it was fine, maybe abit quick but I
      didn't mind, it was leaving me alone by then.
  - phase: return_home
    text: Going home it was fine, the rest was fine.
