# Multiple sclerosis with fatigue: waiting is costly; faster away from her, same near her.
user_id: P04
background:
  diagnosis: Relapsing-remitting multiple sclerosis
  age: 41
  mobility_aid: power wheelchair
  input_methods: [speech, tablet]
  notes: Heat-sensitive fatigue; by lunchtime she has little energy left.
feedback:
  - text: >-
      Honestly the whole thing was painfully slow and I get tired so quickly. In the kitchen it
      could go a lot faster. When it came up to me the speed was fine though.
