"""The simulation: the MuJoCo worlds (:mod:`rhino_bt.sim.world`, their layouts in
:mod:`rhino_bt.sim.layout`), the simulated human, and the skills' success checks
(:mod:`rhino_bt.sim.success`).
"""
