# Scenario 2 of RHINO: the humanoid as an office assistant.
#
# Objects: a baseball cap and a hat rack, a book shelf, a stamp and a paper, a desk lamp.
# Skill tables, intentions and planner parameters: the RHINO paper and its authors' released code; DSL: docs/dsl.md;
# runtime rules: docs/semantics.md. Plain YAML only (the loader refuses anchors and aliases).
#
# What the hands may hold between skills: only the stamp. The cap and the book are handed over
# within one skill and never held between skills, so they are no hand labels. Where the cap is
# (with the human or on the rack) and whether the lamp is on are world state, said openly here
# (the released code hid the lamp in the left hand's occupancy).

scenario: office
title: Humanoid as an office assistant
robot: h1
world: office
rate_hz: 30

hands: {left: [], right: [stamp]}
state: {lamp: [on, off], cap: [human, rack]}
initial: {left: empty, right: empty, lamp: on, cap: human}

planner: {window: 5, stable_frames: 20, interrupt_frames: 30, cancel_frames: 20, cooldown_frames: 30}
safety: {threshold_m: 0.10, resume_margin_m: 0.02, resume_frames: 5, perception_timeout_frames: 3}

skills:
  # ------------------------------------------------------------------ manipulation (ACT)
  settle_cap:
    kind: manipulation
    arm: right
    start: [any, empty]
    end: ['-', '-']
    requires: {cap: human}
    effects: {cap: rack}          # takes the cap from the human's hands, puts it on the rack
    reverse: handover_cap
    on_interrupt: reverse         # give the cap back to the human
    # The human must hand the cap over: never inserted as a prerequisite.
    resolvable: false
    timeout_s: 15
    nominal_s: 7.50
    policy: {type: act, checkpoint: ../models/checkpoints/office/settle_cap.safetensors}

  handover_cap:
    kind: manipulation
    arm: right
    start: [any, empty]
    end: ['-', '-']
    requires: {cap: rack}
    effects: {cap: human}         # takes the cap off the rack and gives it to the human
    reverse: settle_cap
    on_interrupt: reverse         # put the cap back on the rack
    # The human must take the cap (success: the human has received it), and the robot must
    # never give the cap away unasked: not a prerequisite. Nothing needs {cap: human} but
    # settle_cap, so a resolvable handover_cap would only ever plan "hand the cap over, then
    # take it back" for a human who shows a cap they cannot have; such a request is refused.
    resolvable: false
    timeout_s: 15
    nominal_s: 8.64
    policy: {type: act, checkpoint: ../models/checkpoints/office/handover_cap.safetensors}

  pick_book:
    kind: manipulation
    arm: left
    start: [empty, any]
    end: ['-', '-']               # picks the book from the shelf and hands it over
    # The human must receive the book: never a prerequisite (it changes no state either).
    resolvable: false
    # No reverse, and the left hand has no `book` label: withdrawing with the book in hand
    # would leave the robot holding something the state does not know. It finishes handing
    # the book over, then serves the new intention (the safety guard still halts it).
    on_interrupt: finish
    timeout_s: 15
    nominal_s: 10.81
    policy: {type: act, checkpoint: ../models/checkpoints/office/pick_book.safetensors}

  pick_stamp:
    kind: manipulation
    arm: right
    start: [any, empty]
    end: ['-', stamp]
    reverse: place_stamp
    on_interrupt: reverse         # put the stamp back
    timeout_s: 15
    nominal_s: 4.80
    policy: {type: act, checkpoint: ../models/checkpoints/office/pick_stamp.safetensors}

  stamp_paper:
    kind: manipulation
    arm: right
    start: [any, stamp]
    end: ['-', '-']               # exactly one mark on the paper
    # No reverse (a mark cannot be undone). Lifting the stamp off the paper back to the start
    # pose makes at most one mark and keeps the stamp in the right hand, so [-, stamp] holds.
    on_interrupt: return_to_start
    timeout_s: 10
    nominal_s: 5.64
    policy: {type: act, checkpoint: ../models/checkpoints/office/stamp_paper.safetensors}

  place_stamp:
    kind: manipulation
    arm: right
    start: [any, stamp]
    end: ['-', empty]
    reverse: pick_stamp
    on_interrupt: reverse         # grasp the stamp again
    timeout_s: 15
    nominal_s: 4.74
    policy: {type: act, checkpoint: ../models/checkpoints/office/place_stamp.safetensors}

  # The lamp. One learned motion, toggle_lamp, presses the lamp's switch: the same motion
  # turns it off and on, so its effect is `toggle` (on <-> off). Which way the human wants it
  # is said by the intentions: lie_down applies only while the lamp is on, sit_up only while
  # it is off, so a second lie_down in the dark is refused instead of turning the lamp back on.
  toggle_lamp:
    kind: manipulation
    arm: left
    start: [empty, any]
    end: ['-', '-']
    effects: {lamp: toggle}
    # No reverse: an interrupted press withdraws the arm to the start pose, lamp unchanged.
    on_interrupt: return_to_start
    timeout_s: 15
    nominal_s: 5.06
    policy: {type: act, checkpoint: ../models/checkpoints/office/toggle_lamp.safetensors}

  # ------------------------------------------------------------ expressive motions (diffusion)
  # No cheers here: it needs the can, which the office does not have, and the office has no
  # cheers intention.
  wave:
    kind: motion
    arm: right
    start: [any, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/office/motion.safetensors}

  shake_hands:
    kind: motion
    arm: right                    # reaches to the human's hand
    start: [any, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/office/motion.safetensors}

  take_photo:
    kind: motion
    arm: right                    # V-sign while the human holds up a phone
    start: [any, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/office/motion.safetensors}

  thumb_up:
    kind: motion
    arm: dual
    start: [empty, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/office/motion.safetensors}

  spread_hands:
    kind: motion
    arm: dual
    start: [empty, empty]
    policy: {type: diffusion, checkpoint: ../models/checkpoints/office/motion.safetensors}

# The intention transformer that --intention learned (the default of --sim) reads: trained by
# rhino-bt train intention on recordings of this scenario's simulated people (docs/intention.md).
intention_model: {checkpoint: ../models/checkpoints/office/intention.safetensors}

intentions:
  idle: {skill: idle}
  pointing_book: {skill: pick_book}
  handing_cap: {skill: settle_cap}          # the human holds out the cap
  pointing_cap: {skill: handover_cap}       # the human points at the rack: "give me my cap"
  handing_file: {skill: pick_stamp}
  pointing_file: {skill: stamp_paper}       # the resolver inserts pick_stamp when it is missing
  retrieve_file: {skill: place_stamp}
  lie_down: [{when: {lamp: on}, skill: toggle_lamp}]    # lamp off
  sit_up: [{when: {lamp: off}, skill: toggle_lamp}]     # lamp on
  shaking_hand: {skill: shake_hands}
  thumbup: {skill: thumb_up}
  waving: {skill: wave}
  taking_photo: {skill: take_photo}
  spreading_hands: {skill: spread_hands}
  cancel: {cancel: true}
