# The office demo: one run that visits every skill and every intention of scenarios/office.yaml,
# with two refused requests (the cap is not where the gesture needs it), prerequisites inserted
# by the resolver, an interruption undone by a reverse skill, a cancel undone by a reverse
# skill, a hand inside the safety distance and a lost human observation.
#
# Timing (docs/semantics.md, planner of office.yaml, 30 Hz): a gesture becomes the candidate 3 ticks
# after it starts and is accepted 20 ticks later (about t + 0.75 s; the learned intention model
# sees a gesture from about 0.3 s after it starts to 0.4 s before it ends, as the person's pose
# blends in and out, so every gesture is held 1.5 s or more); interrupting a running
# manipulation needs 30 ticks (cancel: 20), i.e. a gesture held > 1.2 s; nothing is accepted for
# 30 ticks after a manipulation ends. A manipulation succeeds after about 0.85 * nominal_s
# (--dry); a motion lasts until about 0.75 s after the gesture stops. Times in the comments are
# approximate starts and ends; state is [left, right] lamp cap.
#
#   rhino-bt tick scenarios/scripts/office_demo.yaml --dry --check

scenario: ../office.yaml
duration_s: 159
timeline:
  # 1. Point at the rack while the human still has the cap: handover_cap requires {cap: rack},
  #    and settle_cap (the only skill that puts it there) needs the human, so it is never a
  #    prerequisite: no path, refused (~1.7 s); nothing changes.
  - {t: 1.0, intention: pointing_cap, hold_s: 1.5}
  # 2. The human hands the cap: settle_cap (~4.7-11.1 s; the expert, which waits for the
  #    human to hold the cap out and let go, ~4.7-16 s) -> cap: rack.
  - {t: 4.0, intention: handing_cap, hold_s: 1.5}
  # 3. Point at the file: stamp_paper needs the stamp, so the resolver inserts pick_stamp
  #    (~22.7-26.8 s) -> [empty, stamp]; stamp_paper starts ~26.8 s and ends ~32.8 s, later than
  #    its 0.85 * 5.64 s because of event 4.
  - {t: 22.0, intention: pointing_file, hold_s: 1.5}
  # 4. Safety: a human hand inside 0.10 m for 1 s while stamping; the task tree pauses and
  #    resumes 5 ticks after the hand has left.
  - {t: 28.0, hand_near_s: 1.0}
  # 5. The human holds out the cap again, but it is on the rack: settle_cap requires
  #    {cap: human}, which no resolvable skill reaches: refused (~36.7 s; late enough for the
  #    experts' stamp_paper, which ends as late as ~35 s when it detours over the cap, plus the
  #    30 quiet ticks after it).
  - {t: 36.0, intention: handing_cap, hold_s: 1.5}
  # 6. Retrieve the file: place_stamp starts (~38.7 s; it would end at ~42.7 s)...
  - {t: 38.0, intention: retrieve_file, hold_s: 1.5}
  # 7. ...interrupted by pointing at the book, held 2 s (> 1.2 s): place_stamp is interrupted
  #    (~41.0 s), its reverse pick_stamp grasps the stamp again (~41.0-45.1 s) -> [empty, stamp];
  #    then pick_book (left hand, the right may hold the stamp) runs ~45.1-55.0 s.
  - {t: 40.0, intention: pointing_book, hold_s: 2.0}
  - {t: 40.0, take: book, within_s: 25}        # the human takes the book held out to it
  # 8. Safety: no human observation for 0.5 s (unsafe after 3 ticks) while the book is handed.
  - {t: 48.0, perception_lost_s: 0.5}
  # 9. The human lies down: toggle_lamp switches the lamp off (~58.7-63.0 s).
  - {t: 58.0, intention: lie_down, hold_s: 1.5}
  # 10. Waving needs an empty right hand: the resolver inserts place_stamp (~66.7-70.7 s)
  #     -> [empty, empty]; the human keeps waving (7 s), wave runs ~70.7-73.7 s.
  - {t: 66.0, intention: waving, hold_s: 7.0}
  # 11. Point at the rack (the cap is there now): handover_cap starts (~76.7 s; it would end
  #     at ~84.0 s)...
  - {t: 76.0, intention: pointing_cap, hold_s: 1.5}
  # 12. ...and the human crosses the arms (cancel, 2 s): handover_cap is interrupted
  #     (~78.7 s) and its reverse settle_cap puts the cap back on the rack (~78.7-85.1 s);
  #     the plan is dropped -> cap: rack.
  - {t: 78.0, intention: cancel, hold_s: 2.0}
  # 13. Point at the rack again: handover_cap (~88.7-96.0 s) -> cap: human.
  - {t: 88.0, intention: pointing_cap, hold_s: 1.5}
  - {t: 88.0, take: cap, within_s: 18}         # and takes the cap back
  # 14. The human sits up: toggle_lamp switches the lamp on again (~105.7-110.0 s).
  - {t: 105.0, intention: sit_up, hold_s: 1.5}
  # 15.-18. The expressive motions, each mirrored while the human performs it.
  - {t: 113.0, intention: shaking_hand, hold_s: 3.5}      # shake_hands ~113.7-117.2 s
  - {t: 119.0, intention: taking_photo, hold_s: 3.5}     # take_photo ~119.7-123.2 s
  - {t: 125.0, intention: thumbup, hold_s: 3.5}          # thumb_up ~125.7-129.2 s
  - {t: 131.0, intention: spreading_hands, hold_s: 3.5}  # spread_hands ~131.7-135.2 s
  # 19. The human hands over a file: pick_stamp as a target this time (~137.7-141.8 s; the
  #     expert, ~137.7-149 s)
  #     -> [empty, stamp].
  - {t: 137.0, intention: handing_file, hold_s: 1.5}
  # 20. Retrieve the file: place_stamp (~151.7-155.7 s) -> [empty, empty].
  - {t: 151.0, intention: retrieve_file, hold_s: 1.5}
expect:
  skills:
    - settle_cap                # 2
    - pick_stamp                # 3, prerequisite
    - stamp_paper               # 3
    - place_stamp               # 6, interrupted by 7
    - pick_stamp                # 7, reverse of place_stamp
    - pick_book                 # 7
    - toggle_lamp               # 9, lamp off
    - place_stamp               # 10, prerequisite
    - wave                      # 10
    - handover_cap              # 11, interrupted by the cancel
    - settle_cap                # 12, reverse of handover_cap
    - handover_cap              # 13
    - toggle_lamp               # 14, lamp on
    - shake_hands               # 15
    - take_photo                # 16
    - thumb_up                  # 17
    - spread_hands              # 18
    - pick_stamp                # 19
    - place_stamp               # 20
  results:                      # every run of each skill, in the order they ran
    settle_cap: [success, success]
    pick_stamp: [success, success, success]
    stamp_paper: success
    place_stamp: [interrupted, success, success]
    pick_book: success
    toggle_lamp: [success, success]
    wave: ended
    handover_cap: [interrupted, success]
    shake_hands: ended
    take_photo: ended
    thumb_up: ended
    spread_hands: ended
  # The lamp is on again after sit_up; office.yaml does not track it (toggle_lamp has no
  # effects, see there), so `lamp: on` holds either way.
  final: {left: empty, right: empty, lamp: on, cap: human}
  refused: [pointing_cap, handing_cap]
