"""The room without the agents, learnt from the ceiling frames: masked running average, light gain, absorption."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from nao_bt.errors import ImageError


@dataclass(frozen=True)
class BackgroundConfig:
    """How the background follows the room and its lighting.

    Attributes:
        gain_step: the lighting gain is estimated on every n-th pixel of every n-th row, [px].
        gain_levels: background values (per channel) whose ratio to the frame counts for the gain; darker
            pixels are noisy and brighter ones clip under a 30 % brighter light, [0..255].
        gain_min_samples: fewer usable sample pixels than this: the gain is taken as 1, [1].
        gain_tolerance: a per-channel gain further than this from 1 rescales the background at once, [1].
        absorb_frames: a pixel away from the agents that differs from the background in this many
            consecutive frames (a lamp switched on, a moved chair) is taken into the background, [frames].
        absorb_colour_frames: the same for a pixel of an agent colour that no track is near (agent-coloured
            furniture seen from the start), [frames] (at most 255).
        relearn_share: when more than this share of the image's pixels is known, foreground and away from the
            agents (a lighting change that is not a gain), the background is re-learnt from the frame at once, [1].
        calm_share: while at most this share of the image's pixels wait to be absorbed (and the light never
            changed), the model reports itself calm (a frame can be compared with it directly), [1].
        light_agreement: a pixel's change counts as a change of light (kept in ``illumination``) only when its
            three channel ratios agree within this factor (a white or tinted light, not a moved object), [1].
    """

    gain_step: int = 8  # [px]
    gain_levels: tuple[int, int] = (20, 190)  # [0..255]
    gain_min_samples: int = 200  # [1]
    gain_tolerance: float = 0.04  # [1]
    absorb_frames: int = 5  # [frames]
    absorb_colour_frames: int = 100  # [frames]
    relearn_share: float = 0.3  # [1]
    calm_share: float = 0.01  # [1]
    light_agreement: float = 1.3  # [1]

    def __post_init__(self) -> None:
        if not 1 <= self.absorb_frames <= self.absorb_colour_frames <= 255:
            raise ValueError(f"background absorb frames: expected 1 <= {self.absorb_frames} <= "
                             f"{self.absorb_colour_frames} <= 255")


def check_image(image: np.ndarray, name: str = "image") -> np.ndarray:
    """Check that an array is an RGB uint8 image.

    Args:
        image: the array to check, shape (h, w, 3), uint8.
        name: what to call it in the error message.

    Returns:
        The same array.

    Raises:
        ImageError: when it is not an (h, w, 3) uint8 array with h, w > 0.
    """
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        got = getattr(image, "shape", type(image).__name__), getattr(image, "dtype", "")
        raise ImageError(f"{name}: expected an RGB uint8 array of shape (h, w, 3), got {got}")
    if image.shape[0] == 0 or image.shape[1] == 0:
        raise ImageError(f"{name}: image is empty, shape {image.shape}")
    return image


def _to_u8(image: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """A float32 image [0..255] rounded to the nearest integer (ties to even) and saturated to uint8.

    The same as ``np.clip(np.rint(image), 0, 255).astype(np.uint8)`` for non-negative values, five times faster.

    Args:
        image: shape (h, w, 3), float32, non-negative.
        out: where to write it, shape (h, w, 3), uint8; None: a new array.
    """
    return cv2.convertScaleAbs(image) if out is None else cv2.convertScaleAbs(image, dst=out)


def _median(x: np.ndarray) -> float:
    """Median of a 1-d float32 array without NaNs, as np.median computes it (mean of the two middle values)."""
    n = x.shape[0]
    k = n // 2
    if n % 2:
        return float(np.partition(x, k)[k])
    p = np.partition(x, [k - 1, k])
    return float((p[k - 1] + p[k]) / x.dtype.type(2))


class BackgroundModel:
    """The room as the camera sees it without the agents: given, or learnt from the frames.

    A pixel not yet seen as background (``known`` False: under an agent since the first frame) counts as
    foreground. ``learn`` fills such pixels as soon as no agent covers them, blends the others slowly,
    and takes a lasting change away from the agents (a lamp, a moved chair) in after ``absorb_frames``.
    ``follow_light`` rescales the background by the frame's per-channel gain (global brightness).

    Attributes:
        image: current background estimate, shape (h, w, 3), float32, [0..255] (0 where not known).
        known: pixels seen as background at least once, shape (h, w), bool.
        rate: blending factor per slow update where the scene matches the background, [1].
        config: lighting and absorption parameters.
        edge: 1 at pixels on or next to the image border or unlit pixels (fish-eye corners), else 0,
            shape (h, w), float64.
        gain: the last lighting gain applied per channel (R, G, B), [1] (1 = no change).
        illumination: the light now relative to the light when the model started, per pixel and channel,
            shape (h, w, 3), float32, [1]: the product of the gains applied and, where a lasting change
            was absorbed and looked like light (channel ratios agreeing), of the ratio new / old.
        relit: whether ``illumination`` differs from 1 anywhere.
        waiting: pixels away from the agents and not of an agent colour that differed from the background in
            the last frame (waiting to be absorbed: a lamp, a moved chair), [px].
        relearned: number of times the whole background was re-learnt (relearn_share exceeded), [1].
    """

    def __init__(self, background: np.ndarray, rate: float = 0.0, known: np.ndarray | None = None,
                 config: BackgroundConfig | None = None) -> None:
        """Start from an image of the room.

        Args:
            background: the empty room, or the first frame, shape (h, w, 3), uint8 RGB.
            rate: per-update blending factor in [0, 1) for pixels that look like background (0 = fixed).
            known: pixels of ``background`` that show the room, shape (h, w), bool; None: all of them.
                Exactly black pixels (unlit fish-eye corners) of ``background`` are always known.
            config: lighting and absorption parameters (None: defaults).
        """
        check_image(background, "background")
        if not 0.0 <= rate < 1.0:
            raise ValueError(f"background rate: expected a value in [0, 1), got {rate}")
        h, w = background.shape[:2]
        self.config = config or BackgroundConfig()
        self.rate = float(rate)
        # Pixels next to the image border or to unlit (exactly black) pixels such as fish-eye corners.
        unlit = background.max(axis=2) == 0
        dead = unlit.astype(np.uint8)
        dead[0, :] = dead[-1, :] = 1
        dead[:, 0] = dead[:, -1] = 1
        self.edge = cv2.dilate(dead, np.ones((3, 3), np.uint8)).astype(np.float64)
        self.known = np.ones((h, w), bool) if known is None else (np.asarray(known, bool) | unlit)
        if self.known.shape != (h, w):
            raise ValueError(f"background known mask: expected shape {(h, w)}, got {self.known.shape}")
        self.image = np.where(self.known[..., None], background, 0).astype(np.float32)
        self._u8 = _to_u8(self.image)
        self._unknown = np.where(self.known, 0, 255).astype(np.uint8)
        self._complete = bool(self.known.all())  # kept up to date where ``known`` changes (_copy)
        self._count = np.zeros((h, w), np.uint8)
        self._diff = np.empty((h, w, 3), np.uint8)  # buffers of foreground()
        self._grey = np.empty((h, w), np.uint8)
        self._frame = np.empty((h, w, 3), np.float32)  # buffer of learn()
        s = self.config.gain_step
        self._grid = (slice(s // 2, None, s), slice(s // 2, None, s))
        self._grid_px = np.arange(h * w).reshape(h, w)[self._grid].ravel()  # flat pixel indices of the grid
        self.gain = np.ones(3)
        self.illumination = np.ones((h, w, 3), np.float32)
        self.relit = False
        self.waiting = 0
        self.relearned = 0
        self._count_win: tuple[slice, slice] | None = None
        self._samples: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        """Image shape (h, w, 3)."""
        return self.image.shape

    @property
    def complete(self) -> bool:
        """Whether every pixel has been seen as background."""
        return self._complete

    @property
    def calm(self) -> bool:
        """Whether the light never changed and little is waiting to be absorbed (frames compare with it directly)."""
        h, w = self.known.shape
        return not self.relit and self.waiting <= self.config.calm_share * h * w

    def foreground(self, image: np.ndarray, threshold: int) -> np.ndarray:
        """Pixels that differ from the background by at least a threshold in some channel, or are not known yet.

        Args:
            image: current frame, shape (h, w, 3), uint8 RGB.
            threshold: smallest absolute channel difference that counts, [0..255].

        Returns:
            Foreground mask, shape (h, w), uint8 (255 = foreground, 0 = background).
        """
        if image.shape != self._diff.shape:
            raise ImageError(f"image: expected shape {self._diff.shape} like the background, got {image.shape}")
        # Into buffers kept between frames: fresh large arrays cost page faults every frame.
        d = cv2.absdiff(image, self._u8, dst=self._diff)
        t = max(int(threshold) - 1, 0)
        h, w = d.shape[:2]
        # 255 in each channel that differs by more than t; the grey of a pixel is then 0 only when none does
        # (the smallest channel weight, blue's, makes 255 into 29). Faster than inRange on three channels.
        flat = d.reshape(h, w * 3)
        cv2.threshold(flat, t, 255, cv2.THRESH_BINARY, dst=flat)
        fg = cv2.threshold(cv2.cvtColor(d, cv2.COLOR_RGB2GRAY, dst=self._grey), 0, 255, cv2.THRESH_BINARY)[1]
        if not self._complete:
            fg = cv2.bitwise_or(fg, self._unknown)
        return fg

    def estimate_gain(self, image: np.ndarray) -> np.ndarray:
        """Per-channel brightness of the frame relative to the background (median ratio over a pixel grid).

        Args:
            image: current frame, shape (h, w, 3), uint8 RGB.

        Returns:
            Gain per channel (R, G, B), shape (3,), [1]; 1 where too few pixels are usable.
        """
        c = self.config
        if self._samples is None:
            bg = self.image[self._grid].reshape(-1, 3)
            lo, hi = c.gain_levels
            ok = (bg >= lo) & (bg <= hi) & self.known[self._grid].reshape(-1, 1)
            both = np.flatnonzero(ok.all(axis=1))  # samples usable in every channel
            self._samples = (bg, ok, self._grid_px[both], bg[both].sum(axis=1))
        bg, ok, both_px, bg_sum = self._samples
        pixels = image.reshape(-1, 3)
        gain = np.ones(3)
        # One median over the channels' sum first: under a steady light it is 1 and the rest is skipped.
        if both_px.size >= c.gain_min_samples:
            # Channel sums of uint8 values are exact in float32 (added column by column: a sum over an axis of
            # three loops row by row).
            fr = np.take(pixels, both_px, axis=0).astype(np.float32)
            fr_sum = fr[:, 0] + fr[:, 1] + fr[:, 2]
            grey = _median(fr_sum / bg_sum)
            if abs(grey - 1.0) <= 0.5 * c.gain_tolerance:
                return gain
        fr = pixels[self._grid_px].astype(np.float32)
        for ch in range(3):
            m = ok[:, ch]
            if int(np.count_nonzero(m)) >= c.gain_min_samples:
                gain[ch] = float(np.median(fr[m, ch] / bg[m, ch]))
        return gain

    def follow_light(self, image: np.ndarray) -> bool:
        """Rescale the background when the frame's global brightness changed (per channel, clipped to 255).

        Args:
            image: current frame, shape (h, w, 3), uint8 RGB.

        Returns:
            Whether the background was rescaled.
        """
        g = self.estimate_gain(image)
        tol = self.config.gain_tolerance
        if not any(abs(x - 1.0) > tol for x in g.tolist()):
            return False
        self.gain = g
        self.illumination *= g.astype(np.float32)
        self.relit = True
        np.minimum(self.image * g.astype(np.float32), 255.0, out=self.image)
        self._samples = None
        self._u8 = _to_u8(self.image)
        return True

    def learn(self, image: np.ndarray, foreground: np.ndarray, keep_out: np.ndarray, agent_colour: np.ndarray,
              blend: bool, hold: np.ndarray | None = None,
              window: tuple[int, int, int, int] | None = None) -> None:
        """Take what the frame shows of the room into the background, never where the agents are.

        Unknown pixels outside ``keep_out`` are copied (of an agent colour: after ``absorb_colour_frames``);
        a pixel outside ``keep_out`` that has been foreground for ``absorb_frames`` consecutive frames is
        copied, one of an agent colour outside ``hold`` after ``absorb_colour_frames``; with
        ``blend`` the known pixels outside ``keep_out`` and away from agent colours are blended at ``rate``.
        When more than ``relearn_share`` of the image's pixels are known, foreground and outside ``keep_out``,
        all of them are copied at once.

        Args:
            image: current frame, shape (h, w, 3), uint8 RGB.
            foreground: this frame's foreground (see ``foreground``), shape (h, w), uint8 or bool.
            keep_out: True around tracked agents (generously), shape (h, w), bool.
            agent_colour: True at and next to pixels of an agent colour (at least where foreground), shape
                (h, w), bool: never blended, absorbed only after ``absorb_colour_frames``.
            blend: also do the slow blending update (every few frames).
            hold: True around the tracked agents only (a subset of ``keep_out``, which also covers other
                candidates), shape (h, w), bool; None: ``keep_out``.
            window: the bounding box (x, y, w, h) of ``foreground``'s pixels (cv2.boundingRect) when the
                caller has it, [px]; None: computed here.
        """
        c = self.config
        fg = np.asarray(foreground, bool)
        count = self._count
        x, y, w, h = cv2.boundingRect(fg.view(np.uint8)) if window is None else window
        win = (slice(y, y + h), slice(x, x + w))
        # Counts live only inside the foreground's bounding box: outside it nothing differs.
        if self._count_win is not None:
            kept = count[win].copy()
            count[self._count_win] = 0
            count[win] = kept
        self._count_win = win if w and h else None
        self.waiting = 0
        if w and h:
            free = ~keep_out[win]
            unheld = free if hold is None else ~hold[win]
            known, colour, f = self.known[win], agent_colour[win], fg[win]
            changed = f & free & known
            if np.count_nonzero(changed) > c.relearn_share * fg.size:
                self._copy(image, win, free)
                count[win] = 0
                self.relearned += 1
                return
            moving = changed & ~colour
            # Agent colours no track holds wait longer; never-seen ones keep counting while an agent passes
            # over them, and are taken only once no track is near.
            colour_wait = f & colour & (unheld if self._complete else unheld | ~known)
            waiting = moving | colour_wait
            cnt = count[win]
            cnt += waiting
            cnt *= waiting
            self.waiting = int(np.count_nonzero(moving))
            copy = None if self._complete else ~known & free & ~colour  # None: nothing to copy
            if int(cnt.max()) >= c.absorb_frames:
                ready = (moving & (cnt >= c.absorb_frames)) | (colour_wait & unheld & (cnt >= c.absorb_colour_frames))
                copy = ready if copy is None else copy | ready
                cnt[ready] = 0
        if blend and self.rate > 0.0:
            mask = (~keep_out & self.known & ~agent_colour).view(np.uint8)
            np.copyto(self._frame, image)  # the frame in float32, in a buffer kept between blends
            cv2.accumulateWeighted(self._frame, self.image, self.rate, mask=mask)
            _to_u8(self.image, self._u8)
            self._samples = None
        if w and h and copy is not None and copy.any():
            self._copy(image, win, copy)

    def update(self, image: np.ndarray, keep_out: np.ndarray) -> None:
        """Blend the frame into the known background outside a keep-out mask (agents, foreground).

        Args:
            image: current frame, shape (h, w, 3), uint8 RGB.
            keep_out: True where the background must not learn, shape (h, w), bool.
        """
        if self.rate <= 0.0:
            return
        mask = (~keep_out & self.known).astype(np.uint8)
        cv2.accumulateWeighted(image.astype(np.float32), self.image, self.rate, mask=mask)
        self._u8 = _to_u8(self.image)
        self._samples = None

    def _copy(self, image: np.ndarray, win: tuple[slice, slice], where: np.ndarray) -> None:
        """Set the background to the frame at some pixels of a window and mark them known; keep changes of light.

        Args:
            image: current frame, shape (h, w, 3), uint8 RGB.
            win: the window (rows, columns).
            where: pixels of the window to copy, shape of the window, bool.
        """
        frame = image[win]
        known = self.known[win]
        old = where & known
        if old.any():
            ratio = (frame[old].astype(np.float32) + 8.0) / (self.image[win][old] + 8.0)
            light = ratio.max(axis=1) <= self.config.light_agreement * ratio.min(axis=1)
            if light.any():
                sel = old.copy()
                sel[old] = light
                ill = self.illumination[win]
                ill[sel] = np.clip(ill[sel] * ratio[light], 0.25, 4.0)
                self.relit = True
        self.image[win][where] = frame[where]
        self._u8[win][where] = frame[where]
        known |= where
        self._unknown[win][where] = 0
        self._complete = bool(self.known.all())
        self._samples = None

    def __repr__(self) -> str:
        return (f"BackgroundModel(shape={self.image.shape}, rate={self.rate}, "
                f"known={self.known.mean():.0%}, gain={np.round(self.gain, 2).tolist()})")
