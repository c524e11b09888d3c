"""The simulated world alone: MuJoCo worlds (:mod:`rhino_bt.sim.world`, their layouts in
:mod:`rhino_bt.sim.layout`), the grasp rules (:mod:`rhino_bt.sim.grasp`), the scripted leader
human and its gestures (:mod:`rhino_bt.sim.human`, :mod:`rhino_bt.sim.gestures`), what
perception reports of it (:mod:`rhino_bt.sim.perception`), the skills' success checks
(:mod:`rhino_bt.sim.success`) and videos (:mod:`rhino_bt.sim.video`).

Nothing here knows a tree, a loop or a policy: the world is what every run, episode and
recorder is built on (:mod:`rhino_bt.eval.rig`).
"""
