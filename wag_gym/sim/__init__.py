"""PyBullet simulation of the planar whole-arm grasp (see :mod:`wag_gym.sim.scene`)."""

from wag_gym.sim.scene import ContactRecord, GraspScene

__all__ = ["GraspScene", "ContactRecord"]
