"""Drawing the analytic walkers with pygame, the way Gymnasium's classic-control envs do."""

from __future__ import annotations

import math

import numpy as np

SCREEN_WIDTH = 600  # the default image size (pixels); the envs' ``width`` and ``height`` set others
SCREEN_HEIGHT = 400
PIXELS_PER_METRE = 180.0  # at the default height: the scale follows the height, so a leg spans the same share
LEG_COLOURS = ((200, 70, 60), (60, 90, 200))  # the two physical legs keep their colours across steps


class WalkerRenderer:
    """Renders a planar walker given in slope-frame coordinates; the camera follows the hip."""

    def __init__(self, render_mode: str, fps: int, width: int = SCREEN_WIDTH, height: int = SCREEN_HEIGHT) -> None:
        try:
            import pygame
        except ImportError as error:  # pragma: no cover - pygame is a dependency
            raise ImportError("rendering needs pygame: pip install pygame") from error
        self._pygame = pygame
        self.render_mode = render_mode
        self.fps = fps
        self.width, self.height = width, height
        self._scale = PIXELS_PER_METRE * height / SCREEN_HEIGHT
        self._screen = None
        self._clock = None

    def draw(self, slope: float, hip: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
             feet: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]], stance_leg: int,
             zmp: float | None, stance_ankle_x: float) -> np.ndarray | None:
        """Draw the hip, both legs (ankle → hip), both feet (heel → toe) and the ZMP; slope-frame metres."""
        pygame = self._pygame
        if self._screen is None:
            # Drawing on a Surface needs no pygame.init(), which would also open the audio device.
            if self.render_mode == "human":
                pygame.display.init()
                self._screen = pygame.display.set_mode((self.width, self.height))
            else:
                self._screen = pygame.Surface((self.width, self.height))
        if self._clock is None:
            self._clock = pygame.time.Clock()
        width, height, scale = self.width, self.height, self._scale
        surface = pygame.Surface((width, height))
        surface.fill((255, 255, 255))
        cos_g, sin_g = math.cos(slope), math.sin(slope)
        centre = hip.copy()

        def to_screen(point: np.ndarray) -> tuple[int, int]:
            # Slope frame → world (the ground tilts down to the right by the slope) → screen pixels.
            rel = point - centre
            wx = rel[0] * cos_g + rel[1] * sin_g
            wy = -rel[0] * sin_g + rel[1] * cos_g
            return int(width / 2 + scale * wx), int(height * 0.35 - scale * wy)

        span = width / scale
        ground = [np.array([centre[0] - span, 0.0]), np.array([centre[0] + span, 0.0])]
        pygame.draw.line(surface, (90, 90, 90), to_screen(ground[0]), to_screen(ground[1]), 3)
        for tick in np.arange(math.floor(centre[0] - span), centre[0] + span, 0.5):
            a = to_screen(np.array([tick, 0.0]))
            b = to_screen(np.array([tick - 0.05, -0.05]))
            pygame.draw.line(surface, (160, 160, 160), a, b, 1)
        for leg in (1 - stance_leg, stance_leg):  # stance leg drawn on top
            colour = LEG_COLOURS[leg]
            pygame.draw.line(surface, colour, to_screen(ankles[leg]), to_screen(hip), 6)
            heel, toe = feet[leg]
            pygame.draw.line(surface, colour, to_screen(heel), to_screen(toe), 4)
        pygame.draw.circle(surface, (30, 30, 30), to_screen(hip), 12)
        if zmp is not None and math.isfinite(zmp):
            pygame.draw.circle(surface, (20, 160, 60), to_screen(np.array([stance_ankle_x + zmp, 0.0])), 5)
        self._screen.blit(surface, (0, 0))
        if self.render_mode == "human":
            pygame.event.pump()
            self._clock.tick(self.fps)
            pygame.display.flip()
            return None
        return np.transpose(np.array(pygame.surfarray.pixels3d(self._screen)), axes=(1, 0, 2))

    def close(self) -> None:
        if self._screen is not None:
            if self.render_mode == "human":
                self._pygame.display.quit()
            self._screen = None
