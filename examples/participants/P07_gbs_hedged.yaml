# Guillain-Barré in recovery: tentative, doubly hedged, no discomfort: no change.
user_id: P07
background:
  diagnosis: Guillain-Barré syndrome, six months into recovery
  age: 45
  mobility_aid: manual wheelchair
  input_methods: [typing]
  notes: Some hand weakness; types slowly.
feedback:
  - text: Maybe it was kind of slow, I guess? Not a big deal really.
