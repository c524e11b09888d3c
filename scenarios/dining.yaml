# Scenario 1 of RHINO: the humanoid as a dining waiter.
#
# Objects on the table: a can, plates with food, a plate stack, a sponge and a tissue box.
# Skill tables, intentions and planner parameters: the RHINO paper and its authors' released code (the paper's table
# puts the plate of pick_plate_from_table in the right hand; its text, the other plate skills
# and the released code use the left hand, and so does this file).
# nominal_s is the paper's measured average duration of each learned policy (the path weight).
# The DSL is docs/dsl.md; the runtime rules (acceptance, interruption, resolver) are docs/semantics.md.
# Plain YAML only: the loader refuses anchors and aliases, so the motion policy is repeated.

scenario: dining
title: Humanoid as a dining waiter
robot: h1
world: dining
rate_hz: 30

hands: {left: [plate], right: [can, sponge]}
state: {}
initial: {left: empty, right: empty}

# The released code's planner: softmax averaged over 5 frames; 20 stable frames start a skill;
# interrupting a running manipulation needs 30 (cancel: 20); 30 frames ignored after a skill ends.
planner: {window: 5, stable_frames: 20, interrupt_frames: 30, cancel_frames: 20, cooldown_frames: 30}
# Any robot key point within 0.10 m of a human hand point halts the task tree; it resumes after
# the distance exceeds 0.12 m for 5 ticks; 3 ticks without a human observation count as unsafe.
safety: {threshold_m: 0.10, resume_margin_m: 0.02, resume_frames: 5, perception_timeout_frames: 3}

skills:
  # ------------------------------------------------------------------ manipulation (ACT)
  pick_can:
    kind: manipulation
    arm: right
    start: [any, empty]
    end: ['-', can]
    reverse: place_can
    on_interrupt: reverse         # put the half-picked can back down
    timeout_s: 15
    nominal_s: 5.31
    policy: {type: act, checkpoint: ../models/checkpoints/dining/pick_can.safetensors}

  place_can:
    kind: manipulation
    arm: right
    start: [any, can]
    end: ['-', empty]
    reverse: pick_can
    on_interrupt: reverse         # grasp the can again
    timeout_s: 15
    nominal_s: 4.10
    policy: {type: act, checkpoint: ../models/checkpoints/dining/place_can.safetensors}

  get_plate_from_human:
    kind: manipulation
    arm: left
    start: [empty, any]
    end: [plate, '-']
    reverse: handover_plate
    on_interrupt: reverse         # give the plate back to the human
    # The human must hand the plate over: the robot cannot do it alone, so the resolver never
    # inserts it as a prerequisite (it only runs when handing_plate asks for it).
    resolvable: false
    timeout_s: 15
    nominal_s: 4.86
    policy: {type: act, checkpoint: ../models/checkpoints/dining/get_plate_from_human.safetensors}

  place_plate_to_stack:
    kind: manipulation
    arm: left
    start: [plate, any]
    end: [empty, '-']
    # No reverse (there is no "pick plate from stack" skill). The grip opens only at the very
    # end of the skill, i.e. at the moment it succeeds, so withdrawing to the pose saved at the
    # start keeps the plate in the left hand and [plate, -] stays true.
    on_interrupt: return_to_start
    timeout_s: 15
    nominal_s: 8.19
    policy: {type: act, checkpoint: ../models/checkpoints/dining/place_plate_to_stack.safetensors}

  pick_plate_from_table:
    kind: manipulation
    arm: dual                     # lifts with both arms, then holds the plate in the left hand
    start: [empty, empty]
    end: [plate, empty]
    # No reverse. Driving both arms back to the pose saved at the start sets a half-lifted
    # plate back on the table where it was, so [empty, empty] stays true.
    on_interrupt: return_to_start
    timeout_s: 15
    nominal_s: 10.75
    policy: {type: act, checkpoint: ../models/checkpoints/dining/pick_plate_from_table.safetensors}

  handover_plate:
    kind: manipulation
    arm: left
    start: [plate, any]
    end: [empty, '-']
    reverse: get_plate_from_human
    on_interrupt: reverse         # take the plate back before the human has it
    # The human must take the plate: never inserted as a prerequisite (otherwise the resolver
    # would prefer it, 5.79 s, to place_plate_to_stack, 8.19 s, to free the left hand, and
    # push the plate into the human's hands unasked).
    resolvable: false
    timeout_s: 15
    nominal_s: 5.79
    policy: {type: act, checkpoint: ../models/checkpoints/dining/handover_plate.safetensors}

  pick_sponge:
    kind: manipulation
    arm: right
    start: [any, empty]
    end: ['-', sponge]
    reverse: place_sponge
    on_interrupt: reverse         # put the sponge back
    timeout_s: 15
    nominal_s: 8.19
    policy: {type: act, checkpoint: ../models/checkpoints/dining/pick_sponge.safetensors}

  brush_with_sponge:
    kind: manipulation
    arm: dual
    start: [plate, sponge]
    end: ['-', '-']
    # Periodic: the robot rubs the sponge on the plate, and the paper's success condition is to
    # keep brushing for 10 s. The released code ends it by a 10 s timeout whatever happened;
    # here the policy reports success once it has brushed 10 s without a break, and a timeout
    # (15 s) means the brushing failed: a sponge that slipped off the plate is seen.
    timeout_s: 15
    # No reverse and nothing to undo: stopping brushing and withdrawing the sponge from the
    # plate to the start pose is all an interruption needs; both hands keep their objects.
    # (`finish` would ignore the human for up to 10 s.)
    on_interrupt: return_to_start
    nominal_s: 10.02
    policy: {type: act, checkpoint: ../models/checkpoints/dining/brush_with_sponge.safetensors}

  place_sponge:
    kind: manipulation
    arm: right
    start: [any, sponge]
    end: ['-', empty]
    reverse: pick_sponge
    on_interrupt: reverse         # grasp the sponge again
    timeout_s: 15
    nominal_s: 5.57
    policy: {type: act, checkpoint: ../models/checkpoints/dining/place_sponge.safetensors}

  pick_tissue:
    kind: manipulation
    arm: left
    start: [empty, any]
    end: ['-', '-']               # pulls a tissue from the box and gives it to the human
    # The human must receive the tissue, so it is never a prerequisite (it changes no
    # occupancy either, so it could never be one).
    resolvable: false
    # No reverse, and a pulled tissue cannot go back into the box; the hands have no `tissue`
    # label, so withdrawing with it would leave the left hand holding something the state does
    # not know. The robot finishes offering it, then serves the new intention (the safety
    # guard still halts it at any time).
    on_interrupt: finish
    timeout_s: 15
    nominal_s: 9.43
    policy: {type: act, checkpoint: ../models/checkpoints/dining/pick_tissue.safetensors}

  # ------------------------------------------------------------ expressive motions (diffusion)
  # A motion mirrors the human's ongoing gesture: it runs until another intention (idle
  # included) has been the candidate for stable_frames ticks. No end: occupancy unchanged.
  cheers:
    kind: motion
    arm: right                    # touches the human's bottle with the can in the right hand
    start: [any, can]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/dining/motion.safetensors}

  wave:
    kind: motion
    arm: right                    # the left hand may be holding a plate
    start: [any, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/dining/motion.safetensors}

  shake_hands:
    kind: motion
    arm: right                    # reaches to the human's hand
    start: [any, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/dining/motion.safetensors}

  take_photo:
    kind: motion
    arm: right                    # V-sign while the human holds up a phone
    start: [any, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/dining/motion.safetensors}

  thumb_up:
    kind: motion
    arm: dual
    start: [empty, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/dining/motion.safetensors}

  spread_hands:
    kind: motion
    arm: dual
    start: [empty, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/dining/motion.safetensors}

# The intention transformer that --intention learned (the default of --sim) reads: trained by
# rhino-bt train intention on recordings of this scenario's simulated people (docs/intention.md).
intention_model: {checkpoint: ../models/checkpoints/dining/intention.safetensors}

intentions:
  idle: {skill: idle}
  cheers: {skill: cheers}                   # the resolver inserts pick_can when the can is missing
  thumbup: {skill: thumb_up}
  shaking_hand: {skill: shake_hands}
  waving: {skill: wave}
  taking_photo: {skill: take_photo}
  spreading_hands: {skill: spread_hands}
  pointing_can: {skill: pick_can}
  pointing_table:                           # place what the right hand holds
    - {when: {right: can}, skill: place_can}
    - {when: {right: sponge}, skill: place_sponge}
  pointing_tissuebox: {skill: pick_tissue}
  pointing_plate: {skill: pick_plate_from_table}
  palmup: {skill: handover_plate}           # the human holds out a palm: hand the plate over
  handing_plate: {skill: get_plate_from_human}
  washing: {skill: brush_with_sponge}       # the resolver inserts pick_sponge when it is missing
  pointing_plates: {skill: place_plate_to_stack}
  pointing_sponge: {skill: pick_sponge}
  cancel: {cancel: true}                    # arms crossed in an X
