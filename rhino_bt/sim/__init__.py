"""The simulation: the MuJoCo worlds (:mod:`rhino_bt.sim.world`, their layouts in
:mod:`rhino_bt.sim.layout`), the scripted leader human (:mod:`rhino_bt.sim.human`), the skills'
success checks (:mod:`rhino_bt.sim.success`) and videos (:mod:`rhino_bt.sim.video`).

Importing any ``rhino_bt.sim`` module selects headless OpenGL (``MUJOCO_GL=egl``) unless the
environment already chose one, because MuJoCo fixes its OpenGL platform when it is first
imported.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
