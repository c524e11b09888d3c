# docs/dsl.md's example scenario, as written, plus the skills it names but does not declare.
scenario: dining                  # id: [a-z][a-z0-9_]*
title: Humanoid as a dining waiter
robot: h1                         # robot profile
world: dining                     # simulated world
rate_hz: 30
hands: {left: [plate], right: [can, sponge]}    # objects each hand may hold
state: {}                         # extra world variables and their values, e.g. {lamp: [on, off]}
initial: {left: empty, right: empty}            # plus one value per state variable
planner: {window: 5, stable_frames: 20, interrupt_frames: 30, cancel_frames: 20, cooldown_frames: 30}
safety: {threshold_m: 0.10, resume_margin_m: 0.02, resume_frames: 5, perception_timeout_frames: 3}
skills:
  pick_can:
    kind: manipulation            # manipulation | motion | idle
    arm: right                    # left | right | dual
    start: [any, empty]           # the paper's [left, right]; the map {right: empty} means the same
    end: ['-', can]               # '-' unchanged; map form {right: can} also accepted
    requires: {}                  # world-state values needed, e.g. {lamp: on}
    effects: {}                   # world-state values after success, e.g. {lamp: off}
    reverse: place_can            # what undoes it when interrupted
    on_interrupt: reverse         # reverse | return_to_start | finish | none
    resolvable: true              # false: needs the human's part, never inserted as a prerequisite
    timeout_s: 15
    success: {threshold: 0.85, warmup_s: 2.0}
    nominal_s: 5.3                # expected duration; the path weight
    policy: {type: act, checkpoint: models/checkpoints/dining/pick_can.pt}
  wave:
    kind: motion
    arm: dual
    start: [any, empty]
    policy: {type: diffusion, checkpoint: models/checkpoints/motion.pt}
  # --- not in docs/dsl.md's sketch: the skills it names without declaring ---
  place_can:
    arm: right
    start: [any, can]
    end: ['-', empty]
    reverse: pick_can
    nominal_s: 4.10
  pick_sponge:
    start: [any, empty]
    end: ['-', sponge]
    reverse: place_sponge
    nominal_s: 8.19
  place_sponge:
    start: [any, sponge]
    end: ['-', empty]
    reverse: pick_sponge
    nominal_s: 5.57
  brush_with_sponge:
    arm: dual
    start: [plate, sponge]
    timeout_s: 10
    nominal_s: 10.02
  get_plate_from_human:
    arm: left
    start: [empty, any]
    end: [plate, '-']
    resolvable: false
    nominal_s: 4.86
  cheers:
    kind: motion
    start: [any, can]
    policy: {type: diffusion, checkpoint: models/checkpoints/motion.pt}
intentions:
  idle: {skill: idle}
  pointing_can: {skill: pick_can}
  pointing_table:                 # context-dependent: the first case whose `when` matches
    - {when: {right: can}, skill: place_can}
    - {when: {right: sponge}, skill: place_sponge}
  washing: {skill: brush_with_sponge}   # the resolver inserts pick_sponge when it is missing
  cancel: {cancel: true}
  cheers: {skill: cheers}
