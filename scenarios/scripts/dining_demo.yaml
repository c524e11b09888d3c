# The dining demo: one run that visits every skill and every intention of scenarios/dining.yaml,
# with an interruption undone by a reverse skill, prerequisites inserted by the resolver, a
# cancel, a hand inside the safety distance and a lost human observation. The one plate goes
# round: the robot picks it from the table, hands it to the human, gets it back, washes it and
# puts it on the stack.
#
# Timing (docs/semantics.md, planner of dining.yaml, 30 Hz): a gesture becomes the candidate 3 ticks
# after it starts and is accepted 20 ticks later (about t + 0.75 s; the learned intention model
# sees a gesture from about 0.3 s after it starts to 0.4 s before it ends, as the person's pose
# blends in and out, so every gesture is held 1.5 s or more); interrupting a running
# manipulation needs 30 ticks (cancel: 20), i.e. a gesture held > 1.2 s; nothing is accepted for
# 30 ticks after a manipulation ends. A manipulation succeeds after about 0.85 * nominal_s
# (--dry) or when its success check holds (--sim: the scripted experts, whose times vary with
# the layout and the person); a motion lasts until about 0.75 s after the gesture stops. Each
# request leaves room for the slower of the two plus a margin. Times in the comments are
# approximate starts and ends; state is [left, right].
#
#   rhino-bt tick scenarios/scripts/dining_demo.yaml --dry --check
#   rhino-bt tick scenarios/scripts/dining_demo.yaml --sim --check --layout 2 --person 1

scenario: ../dining.yaml
duration_s: 176
timeline:
  # 1. Point at the can: pick_can starts (~1.7 s).
  - {t: 1.0, intention: pointing_can, hold_s: 1.5}
  # 2. Interruption: the human waves while the can is being picked, long enough (> 1.2 s) to
  #    interrupt. Waving needs an empty right hand: pick_can is interrupted (~4.1 s), its
  #    reverse place_can puts the can back (~4.1-7.6 s, [empty, empty] again), then wave runs
  #    while the human still waves (~7.6-9.7 s).
  - {t: 3.0, intention: waving, hold_s: 6.0}
  # 3. Point at a plate on the table: pick_plate_from_table lifts it with both hands
  #    (~12.7-21.9 s) -> [plate, empty].
  - {t: 12.0, intention: pointing_plate, hold_s: 1.5}
  # 4. Palm up: handover_plate holds the plate out (~24.7-29.7 s) and the human takes it
  #    -> [empty, empty].
  - {t: 24.0, intention: palmup, hold_s: 1.5}
  - {t: 24.0, take: plate, within_s: 12}
  # 5. The human hands the plate back: get_plate_from_human (~32.7-37 s) -> [plate, empty].
  - {t: 32.0, intention: handing_plate, hold_s: 1.5}
  # 6. Washing: brush_with_sponge needs [plate, sponge], so the resolver inserts pick_sponge
  #    (~40.7-48 s) -> [plate, sponge]; brushing starts ~48-50 s and ends by its 10 s timeout,
  #    plus the time the safety guard paused it (events 7 and 8): ~60-63 s.
  - {t: 40.0, intention: washing, hold_s: 2.0}
  # 7. Safety: a human hand inside 0.10 m for 1.5 s while brushing; the task tree pauses (the
  #    timeout does not count) and resumes 5 ticks after the hand has left.
  - {t: 53.0, hand_near_s: 1.5}
  # 8. Safety: no human observation for 0.5 s (unsafe after 3 ticks), again while brushing.
  - {t: 57.0, perception_lost_s: 0.5}
  # 9. Point at the table with the sponge in the right hand: place_sponge (~66.7-71.4 s)
  #    -> [plate, empty].
  - {t: 66.0, intention: pointing_table, hold_s: 1.5}
  # 10. Point at the plate stack: place_plate_to_stack (~74.7-81.7 s) -> [empty, empty].
  - {t: 74.0, intention: pointing_plates, hold_s: 1.5}
  # 11. Cheers needs the can: the resolver inserts pick_can (~85.7-91.3 s) -> [empty, can];
  #     the human keeps raising the bottle (10 s) so that cheers still has a gesture to mirror
  #     (~91.3-95.7 s).
  - {t: 85.0, intention: cheers, hold_s: 10.0}
  # 12. Point at the table with the can: place_can starts (~98.7 s; it would end at ~102 s)...
  - {t: 98.0, intention: pointing_table, hold_s: 1.5}
  # 13. ...and the human crosses the arms (cancel, 2 s): place_can is interrupted (~100.7 s)
  #     and its reverse pick_can grasps the can again (~100.7-105.3 s); the plan is dropped
  #     -> [empty, can].
  - {t: 100.0, intention: cancel, hold_s: 2.0}
  # 14. Waving again: the resolver inserts place_can (~109.7-113.2 s) -> [empty, empty]; the
  #     human keeps waving (8 s), wave runs ~113.2-117.7 s.
  - {t: 109.0, intention: waving, hold_s: 8.0}
  # 15.-18. The other expressive motions, each mirrored while the human performs it.
  - {t: 120.0, intention: shaking_hand, hold_s: 3.5}     # shake_hands ~120.7-124.2 s
  - {t: 126.0, intention: taking_photo, hold_s: 3.5}     # take_photo ~126.7-130.2 s
  - {t: 132.0, intention: thumbup, hold_s: 3.5}          # thumb_up ~132.7-136.2 s
  - {t: 138.0, intention: spreading_hands, hold_s: 3.5}  # spread_hands ~138.7-142.2 s
  # 19. Point at the tissue box: pick_tissue pulls a tissue and holds it out (~144.7-153 s);
  #     the human takes it.
  - {t: 144.0, intention: pointing_tissuebox, hold_s: 1.5}
  - {t: 144.0, take: tissue, within_s: 15}
  # 20. Point at the sponge: pick_sponge as a target this time (~156.7-164 s) -> [empty, sponge].
  - {t: 156.0, intention: pointing_sponge, hold_s: 1.5}
  # 21. Point at the table: place_sponge (~167.7-172.4 s) -> [empty, empty].
  - {t: 167.0, intention: pointing_table, hold_s: 1.5}
expect:
  skills:
    - pick_can                  # 1, interrupted by 2
    - place_can                 # 2, reverse of pick_can
    - wave                      # 2
    - pick_plate_from_table     # 3
    - handover_plate            # 4
    - get_plate_from_human      # 5
    - pick_sponge               # 6, prerequisite
    - brush_with_sponge         # 6, 10 s of brushing
    - place_sponge              # 9
    - place_plate_to_stack      # 10
    - pick_can                  # 11, prerequisite
    - cheers                    # 11
    - place_can                 # 12, interrupted by the cancel
    - pick_can                  # 13, reverse of place_can
    - place_can                 # 14, prerequisite
    - wave                      # 14
    - shake_hands               # 15
    - take_photo                # 16
    - thumb_up                  # 17
    - spread_hands              # 18
    - pick_tissue               # 19
    - pick_sponge               # 20
    - place_sponge              # 21
  results:                      # every run of each skill, in the order they ran
    pick_can: [interrupted, success, success]
    place_can: [success, interrupted, success]
    wave: [ended, ended]
    pick_plate_from_table: success
    handover_plate: success
    get_plate_from_human: success
    pick_sponge: [success, success]
    brush_with_sponge: success
    place_sponge: [success, success]
    place_plate_to_stack: success
    cheers: ended
    shake_hands: ended
    take_photo: ended
    thumb_up: ended
    spread_hands: ended
    pick_tissue: success
  final: {left: empty, right: empty}
  refused: []
