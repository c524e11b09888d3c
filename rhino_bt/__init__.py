"""rhino-bt: RHINO's reactive humanoid-human interaction as a declarative behaviour tree.

Importing the package selects headless OpenGL for MuJoCo (``MUJOCO_GL=egl``) unless the
environment already chose one: MuJoCo fixes its OpenGL platform when it is first imported, and
the simulation's cameras and videos render without a display.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
