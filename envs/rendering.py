"""Pygame output shared by the environments: a lazily opened window and headless RGB frames.

Environments draw on a ``pygame.Surface`` (no display needed), then either return it as an
``rgb_array`` frame or show it through ``PygameWindow``. pygame is imported only when
something is drawn, and the window is never pickled, so environments stay picklable and run
on headless machines.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PygameWindow", "surface_to_rgb"]


def surface_to_rgb(surf) -> np.ndarray:
    """A pygame Surface as a uint8 ``H x W x 3`` array."""
    import pygame

    return np.ascontiguousarray(np.transpose(pygame.surfarray.array3d(surf), (1, 0, 2)))


class PygameWindow:
    """Mixin for a ``gym.Env`` with ``render_mode="human"``: ``_show`` blits a surface to a
    window opened on first use; ``close`` shuts it; pickling drops it (recreated lazily)."""

    _window = None
    _clock = None

    def _show(self, surf, caption: str) -> None:
        import pygame

        if self._window is None:
            pygame.display.init()  # not pygame.init(): no audio device is needed
            self._window = pygame.display.set_mode(surf.get_size())
            pygame.display.set_caption(caption)
            self._clock = pygame.time.Clock()
        self._window.blit(surf, (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self.metadata["render_fps"])

    def close(self):
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None
            self._clock = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_window", None)  # pygame objects do not pickle
        state.pop("_clock", None)
        return state
