# The dining demo: one run that visits every skill and every intention of scenarios/dining.yaml,
# with an interruption undone by a reverse skill, prerequisites inserted by the resolver, a
# cancel, a hand inside the safety distance and a lost human observation.
#
# Timing (DESIGN §4, planner of dining.yaml, 30 Hz): a gesture becomes the candidate 3 ticks
# after it starts and is accepted 20 ticks later (about t + 0.75 s); interrupting a running
# manipulation needs 30 ticks (cancel: 20), i.e. a gesture held > 1.2 s; nothing is accepted for
# 30 ticks after a manipulation ends. A manipulation succeeds after about 0.85 * nominal_s
# (--dry); a motion lasts until about 0.75 s after the gesture stops. Times in the comments are
# approximate starts and ends, state is [left, right].
#
#   rhino-bt tick scenarios/scripts/dining_demo.yaml --dry --check

scenario: ../dining.yaml
duration_s: 162
timeline:
  # 1. Point at the can: pick_can starts (~1.7 s; it would end at ~6.3 s).
  - {t: 1.0, intention: pointing_can, hold_s: 1.0}
  # 2. Interruption: the human hands a plate while the can is being picked, and holds it long
  #    enough (2 s > 1.2 s) to interrupt. pick_can is interrupted (~4.1 s); its reverse
  #    place_can puts the can back (~4.1-7.6 s, [empty, empty] again); then
  #    get_plate_from_human runs (~7.6-11.7 s) -> [plate, empty].
  - {t: 3.0, intention: handing_plate, hold_s: 2.0}
  # 3. Washing: brush_with_sponge needs [plate, sponge], so the resolver inserts pick_sponge
  #    (~14.7-21.7 s) -> [plate, sponge]; brushing starts ~21.7 s and ends by its 10 s timeout,
  #    plus the time the safety guard paused it (events 4 and 5): ~34 s.
  - {t: 14.0, intention: washing, hold_s: 1.5}
  # 4. Safety: a human hand inside 0.10 m for 1.5 s while brushing; the task tree pauses (the
  #    timeout does not count) and resumes 5 ticks after the hand has left.
  - {t: 24.0, hand_near_s: 1.5}
  # 5. Safety: no human observation for 0.5 s (unsafe after 3 ticks), again while brushing.
  - {t: 28.0, perception_lost_s: 0.5}
  # 6. Point at the table with the sponge in the right hand: place_sponge (~38.7-43.5 s)
  #    -> [plate, empty].
  - {t: 38.0, intention: pointing_table, hold_s: 1.0}
  # 7. Palm up: handover_plate (~46.7-51.7 s) -> [empty, empty].
  - {t: 46.0, intention: palmup, hold_s: 1.0}
  # 8. Cheers needs the can: the resolver inserts pick_can (~54.7-59.3 s) -> [empty, can];
  #    the human keeps raising the bottle (8 s) so that cheers still has a gesture to mirror
  #    (~59.3-62.7 s).
  - {t: 54.0, intention: cheers, hold_s: 8.0}
  # 9. Point at the table with the can: place_can starts (~66.7 s; it would end at ~70.2 s)...
  - {t: 66.0, intention: pointing_table, hold_s: 1.0}
  # 10. ...and the human crosses the arms (cancel, 1.5 s): place_can is interrupted (~68.7 s)
  #     and its reverse pick_can grasps the can again (~68.7-73.2 s); the plan is dropped
  #     -> [empty, can].
  - {t: 68.0, intention: cancel, hold_s: 1.5}
  # 11. Waving needs an empty right hand: the resolver inserts place_can (~76.7-80.2 s) ->
  #     [empty, empty]; the human keeps waving (7 s), wave runs ~80.2-83.7 s.
  - {t: 76.0, intention: waving, hold_s: 7.0}
  # 12.-15. The other expressive motions, each mirrored while the human performs it.
  - {t: 86.0, intention: shaking_hand, hold_s: 3.5}      # shake_hands ~86.7-90.2 s
  - {t: 92.0, intention: taking_photo, hold_s: 3.5}      # take_photo ~92.7-96.2 s
  - {t: 98.0, intention: thumbup, hold_s: 3.5}           # thumb_up ~98.7-102.2 s
  - {t: 104.0, intention: spreading_hands, hold_s: 3.5}  # spread_hands ~104.7-108.2 s
  # 16. Point at a plate on the table: pick_plate_from_table (~110.7-119.9 s) -> [plate, empty].
  - {t: 110.0, intention: pointing_plate, hold_s: 1.0}
  # 17. Point at the plate stack: place_plate_to_stack (~122.7-129.7 s) -> [empty, empty].
  - {t: 122.0, intention: pointing_plates, hold_s: 1.0}
  # 18. Point at the tissue box: pick_tissue pulls a tissue and gives it (~132.7-140.8 s).
  - {t: 132.0, intention: pointing_tissuebox, hold_s: 1.0}
  # 19. Point at the sponge: pick_sponge as a target this time (~143.7-150.7 s) -> [empty, sponge].
  - {t: 143.0, intention: pointing_sponge, hold_s: 1.0}
  # 20. Point at the table: place_sponge (~153.7-158.4 s) -> [empty, empty].
  - {t: 153.0, intention: pointing_table, hold_s: 1.0}
expect:
  skills:
    - pick_can                  # 1, interrupted by 2
    - place_can                 # 2, reverse of pick_can
    - get_plate_from_human      # 2
    - pick_sponge               # 3, prerequisite
    - brush_with_sponge         # 3, ends by timeout
    - place_sponge              # 6
    - handover_plate            # 7
    - pick_can                  # 8, prerequisite
    - cheers                    # 8
    - place_can                 # 9, interrupted by the cancel
    - pick_can                  # 10, reverse of place_can
    - place_can                 # 11, prerequisite
    - wave                      # 11
    - shake_hands               # 12
    - take_photo                # 13
    - thumb_up                  # 14
    - spread_hands              # 15
    - pick_plate_from_table     # 16
    - place_plate_to_stack      # 17
    - pick_tissue               # 18
    - pick_sponge               # 19
    - place_sponge              # 20
  results:                      # the result of each skill's last run
    pick_can: success
    place_can: success
    get_plate_from_human: success
    pick_sponge: success
    brush_with_sponge: timeout
    place_sponge: success
    handover_plate: success
    cheers: ended
    wave: ended
    shake_hands: ended
    take_photo: ended
    thumb_up: ended
    spread_hands: ended
    pick_plate_from_table: success
    place_plate_to_stack: success
    pick_tissue: success
  final: {left: empty, right: empty}
  refused: []
