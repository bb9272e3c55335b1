"""Rendering of the environment: headless frames of the PyBullet scene and a matplotlib window.

Rolling links are drawn blue, sliding links orange, free links grey (the paper's fig. 11 draws
them thick and thin). Frames come from PyBullet's TinyRenderer, so rendering needs no display.
"""

from __future__ import annotations

import numpy as np

from wag_gym.modes import ContactMode

__all__ = ["LINK_COLORS", "check_render_size", "render_frame", "HumanWindow"]

#: RGBA colour of a link by its contact state.
LINK_COLORS = {
    "-": (0.55, 0.55, 0.55, 1.0),
    "R": (0.15, 0.35, 0.85, 1.0),
    "S": (0.95, 0.5, 0.1, 1.0),
}

#: Largest frame side [px] (TinyRenderer allocates width x height x 4 bytes several times).
MAX_RENDER_SIDE = 4096


def check_render_size(render_size) -> tuple[int, int]:
    """``(width, height)`` as two integers in [1, :data:`MAX_RENDER_SIDE`].

    Raises:
        ValueError: naming the bad value.
    """
    try:
        w, h = render_size
        ok = all(
            isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (w, h)
        ) and all(1 <= int(v) <= MAX_RENDER_SIDE for v in (w, h))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(
            f"render_size must be (width, height), two integers in [1, {MAX_RENDER_SIDE}] px, "
            f"got {render_size!r}"
        )
    return int(w), int(h)


def render_frame(scene, mode: ContactMode, size: tuple[int, int]) -> np.ndarray:
    """An RGB frame of ``scene`` with the links coloured by ``mode``.

    Args:
        scene: A :class:`~wag_gym.sim.scene.GraspScene` at the state to show.
        mode: The current contact mode.
        size: ``(width, height)`` [px], checked by :func:`check_render_size`.

    Returns:
        ``uint8`` array of shape (height, width, 3).
    """
    scene.set_link_colors([LINK_COLORS[c] for c in mode.text])
    return scene.render_rgb(*size)


class HumanWindow:
    """A matplotlib window that shows frames (``render_mode="human"``)."""

    def __init__(self, fps: float) -> None:
        self.fps = float(fps)
        self._fig = None
        self._img = None

    def show(self, frame: np.ndarray) -> None:
        """Show ``frame`` and let the GUI breathe for one frame period."""
        import matplotlib.pyplot as plt

        if self._fig is None:
            self._fig, ax = plt.subplots()
            self._img = ax.imshow(frame)
            ax.set_axis_off()
        else:
            self._img.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        """Close the window, if open."""
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = self._img = None

    def __getstate__(self) -> dict:
        """A window is not pickled (a copy opens its own)."""
        return {"fps": self.fps, "_fig": None, "_img": None}
