# Stroke with left neglect: the left side is where surprises come from.
user_id: P03
background:
  diagnosis: Right hemisphere stroke with left hemiplegia and left visual neglect
  age: 67
  mobility_aid: manual wheelchair pushed by a caregiver
  input_methods: [speech]
  notes: Does not notice things on the left unless told. Daughter helps at meals.
feedback:
  - text: >-
      When it came from my left side it startled me, I never saw it coming. It should warn me
      when it is on my left. On my right it was fine. It also moved a bit fast when it was near me.
