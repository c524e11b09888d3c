# docs/dsl.md's example script, pointed at the design example scenario.
scenario: ../design_example.yaml          # relative to this file
duration_s: 40
people: {seed: 3}                 # optional: which simulated person performs the gestures
timeline:
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}   # the human shows it for hold_s, then idle
  - {t: 12.0, intention: cheers, hold_s: 3.0}
  - {t: 20.0, hand_near_s: 1.5}                      # a human hand inside the safety distance
  - {t: 25.0, perception_lost_s: 0.5}                # no human observation
  - {t: 30.0, outcome: {skill: place_can, result: timeout}}   # --dry only: force the next outcome
expect:
  skills: [pick_can, cheers]      # skills started, in order (prerequisites and reverses included)
  results: {pick_can: success}    # optional per-skill result of its last run
  final: {left: empty, right: can}
  refused: []                     # intentions refused for lack of a path
