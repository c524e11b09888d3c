"""Training-time augmentation of an ACT policy's inputs: camera images and the joint state.

A skill policy is trained on a few dozen demonstrations, so it is shown each frame a little
differently every time, as the paper's released code does with torchvision's transforms. They
are written here in plain torch on (B, 3, H, W) float batches in [0, 1], every sample with its
own random parameters, all drawn from one ``torch.Generator`` (the same seed gives the same
batch):

- colour jitter (torchvision's ``ColorJitter``): brightness and contrast and saturation factors
  drawn from ``[1 - x, 1 + x]``, and a hue shift approximated by a rotation of the chroma plane
  of YIQ (exact for grey, close to an HSV hue shift for the small angles used);
- a small geometric warp (``RandomAffine`` with ``RandomPerspective``): rotation of a few
  degrees, translation of a few percent, scale within ±5 %, and, with some probability, the
  corners moved by a few percent; one homography per sample, sampled with ``grid_sample``
  (pixels brought in from outside the image are black, torchvision's fill 0);
- a Gaussian blur (``GaussianBlur``) with a random sigma, applied with some probability.

:func:`add_state_noise` adds Gaussian noise to the normalised joint state (ACTPolicy adds
``ACTConfig.state_noise`` of it in training).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F


@dataclass(frozen=True)
class AugmentConfig:
    """How much the training images are varied (module docstring).

    Args:
        enabled: False: :func:`augment_images` returns its input unchanged (see :meth:`off`).
        brightness: brightness factor drawn from ``[1 - brightness, 1 + brightness]``.
        contrast: contrast factor drawn from ``[1 - contrast, 1 + contrast]``.
        saturation: saturation factor drawn from ``[1 - saturation, 1 + saturation]``.
        hue: hue shift drawn from ``[-hue, hue]`` turns (at most 0.5).
        degrees: rotation drawn from ``[-degrees, degrees]``.
        translate: shift drawn from ``[-translate, translate]`` of the width and of the height.
        scale: zoom drawn from ``[1 - scale, 1 + scale]``.
        perspective: how far each corner may move, as a fraction of the width and the height.
        perspective_p: the probability that a sample's corners are moved.
        blur_p: the probability that a sample is blurred.
        blur_sigma: (low, high) of the blur's sigma in pixels.
        blur_kernel: the blur kernel's size in pixels (odd).

    Raises:
        ValueError: for a negative amount, a probability outside [0, 1] or an even kernel.
    """

    enabled: bool = True
    brightness: float = 0.3
    contrast: float = 0.4
    saturation: float = 0.5
    hue: float = 0.05
    degrees: float = 5.0
    translate: float = 0.04
    scale: float = 0.05
    perspective: float = 0.05
    perspective_p: float = 0.5
    blur_p: float = 0.3
    blur_sigma: tuple[float, float] = (0.1, 1.5)
    blur_kernel: int = 5

    def __post_init__(self) -> None:
        object.__setattr__(self, "blur_sigma", tuple(self.blur_sigma))
        for name in ("brightness", "contrast", "saturation", "hue", "degrees", "translate", "scale", "perspective"):
            if getattr(self, name) < 0:
                raise ValueError(f"AugmentConfig.{name} must not be negative, got {getattr(self, name)}")
        if self.brightness > 1 or self.contrast > 1 or self.saturation > 1 or self.scale >= 1:
            raise ValueError("AugmentConfig.brightness, contrast and saturation must be at most 1, scale below 1 "
                             "(a factor 1 - x must stay non-negative)")
        if self.hue > 0.5:
            raise ValueError(f"AugmentConfig.hue is in turns, at most 0.5, got {self.hue}")
        for name in ("perspective_p", "blur_p"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"AugmentConfig.{name} is a probability, got {getattr(self, name)}")
        low, high = self.blur_sigma
        if not 0 < low <= high:
            raise ValueError(f"AugmentConfig.blur_sigma must be (low, high) with 0 < low <= high, "
                             f"got {self.blur_sigma}")
        if self.blur_kernel < 1 or self.blur_kernel % 2 == 0:
            raise ValueError(f"AugmentConfig.blur_kernel must be odd and positive, got {self.blur_kernel}")

    @classmethod
    def off(cls) -> AugmentConfig:
        """No augmentation: :func:`augment_images` returns its input.

        Returns:
            The configuration.
        """
        return cls(enabled=False)


def _uniform(generator: torch.Generator | None, n: int, low: float, high: float) -> torch.Tensor:
    return low + (high - low) * torch.rand(n, generator=generator)


def _grey(images: torch.Tensor) -> torch.Tensor:
    """(B, 1, H, W) luma of (B, 3, H, W) RGB (ITU-R 601, torchvision's weights)."""
    r, g, b = images.unbind(1)
    return (0.299 * r + 0.587 * g + 0.114 * b).unsqueeze(1)


# RGB to YIQ; a rotation in the (I, Q) plane turns the hue and keeps the luma.
_RGB_TO_YIQ = torch.tensor([[0.299, 0.587, 0.114], [0.596, -0.274, -0.322], [0.211, -0.523, 0.312]])
_YIQ_TO_RGB = torch.linalg.inv(_RGB_TO_YIQ)


def _colour_jitter(images: torch.Tensor, config: AugmentConfig, generator: torch.Generator | None) -> torch.Tensor:
    n = images.shape[0]
    b = _uniform(generator, n, 1 - config.brightness, 1 + config.brightness)
    c = _uniform(generator, n, 1 - config.contrast, 1 + config.contrast)
    s = _uniform(generator, n, 1 - config.saturation, 1 + config.saturation)
    h = _uniform(generator, n, -config.hue, config.hue)
    b, c, s = (v.to(images).view(n, 1, 1, 1) for v in (b, c, s))
    x = (images * b).clamp(0, 1)
    mean = _grey(x).mean(dim=(2, 3), keepdim=True)
    x = ((x - mean) * c + mean).clamp(0, 1)
    grey = _grey(x)
    x = ((x - grey) * s + grey).clamp(0, 1)
    if config.hue > 0:
        angle = 2 * math.pi * h
        cos, sin, one, zero = torch.cos(angle), torch.sin(angle), torch.ones(n), torch.zeros(n)
        rotation = torch.stack([torch.stack([one, zero, zero], -1), torch.stack([zero, cos, -sin], -1),
                                torch.stack([zero, sin, cos], -1)], -2)  # (n, 3, 3)
        mix = (_YIQ_TO_RGB @ rotation @ _RGB_TO_YIQ).to(images)
        rotated: torch.Tensor = torch.einsum("nij,njhw->nihw", mix, x)
        x = rotated.clamp(0, 1)
    return x


def _homographies(n: int, height: int, width: int, config: AugmentConfig,
                  generator: torch.Generator | None) -> torch.Tensor:
    """(n, 3, 3) maps from output to input pixels, in ``affine_grid``'s normalised coordinates."""
    angle = torch.deg2rad(_uniform(generator, n, -config.degrees, config.degrees))
    zoom = _uniform(generator, n, 1 - config.scale, 1 + config.scale)
    shift = _uniform(generator, 2 * n, -config.translate, config.translate).view(n, 2) * 2  # [-1, 1] spans 2
    cos, sin = torch.cos(angle) / zoom, torch.sin(angle) / zoom
    aspect = height / width  # a rotation in pixels is a sheared one in the normalised square
    affine = torch.zeros(n, 3, 3)
    affine[:, 0, 0], affine[:, 0, 1], affine[:, 0, 2] = cos, -sin * aspect, shift[:, 0]
    affine[:, 1, 0], affine[:, 1, 1], affine[:, 1, 2] = sin / aspect, cos, shift[:, 1]
    affine[:, 2, 2] = 1
    corners = torch.tensor([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]).expand(n, 4, 2)
    moved = corners + _uniform(generator, 8 * n, -2 * config.perspective, 2 * config.perspective).view(n, 4, 2)
    keep = torch.rand(n, generator=generator) >= config.perspective_p
    moved = torch.where(keep.view(n, 1, 1), corners, moved)
    return _homography_between(corners, moved) @ affine


def _homography_between(source: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """(n, 3, 3) homographies taking the 4 ``source`` points (n, 4, 2) to ``target``."""
    n = source.shape[0]
    x, y = source.unbind(-1)
    u, v = target.unbind(-1)
    one, zero = torch.ones_like(x), torch.zeros_like(x)
    rows_u = torch.stack([x, y, one, zero, zero, zero, -u * x, -u * y], -1)
    rows_v = torch.stack([zero, zero, zero, x, y, one, -v * x, -v * y], -1)
    system = torch.cat([rows_u, rows_v], 1)  # (n, 8, 8)
    h = torch.linalg.solve(system, torch.cat([u, v], 1).unsqueeze(-1)).squeeze(-1)
    return torch.cat([h, torch.ones(n, 1)], 1).view(n, 3, 3)


def _warp(images: torch.Tensor, config: AugmentConfig, generator: torch.Generator | None) -> torch.Tensor:
    n, _, height, width = images.shape
    homography = _homographies(n, height, width, config, generator).to(images.device, images.dtype)
    base = F.affine_grid(torch.eye(2, 3, dtype=images.dtype, device=images.device).expand(n, 2, 3),
                         [n, 3, height, width], align_corners=False)  # (n, H, W, 2) output coordinates
    ones = torch.ones_like(base[..., :1])
    mapped = torch.cat([base, ones], -1).view(n, -1, 3) @ homography.transpose(1, 2)
    grid = (mapped[..., :2] / mapped[..., 2:].clamp_min(1e-6)).view(n, height, width, 2)
    return F.grid_sample(images, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


def _blur(images: torch.Tensor, config: AugmentConfig, generator: torch.Generator | None) -> torch.Tensor:
    n, channels, height, width = images.shape
    sigma = _uniform(generator, n, *config.blur_sigma)
    chosen = torch.rand(n, generator=generator) < config.blur_p
    if not bool(chosen.any()):
        return images
    half = config.blur_kernel // 2
    offsets = torch.arange(-half, half + 1, dtype=torch.float32)
    kernel = torch.exp(-0.5 * (offsets / sigma[chosen].unsqueeze(1)) ** 2)
    kernel = (kernel / kernel.sum(1, keepdim=True)).to(images.device, images.dtype)  # (m, k)
    picked = images[chosen.to(images.device)]
    m = picked.shape[0]
    weights = kernel.repeat_interleave(channels, 0)  # one kernel per (sample, channel)
    x = picked.reshape(1, m * channels, height, width)
    x = F.conv2d(F.pad(x, (half, half, 0, 0), mode="replicate"), weights.view(-1, 1, 1, config.blur_kernel),
                 groups=m * channels)
    x = F.conv2d(F.pad(x, (0, 0, half, half), mode="replicate"), weights.view(-1, 1, config.blur_kernel, 1),
                 groups=m * channels)
    out = images.clone()
    out[chosen.to(images.device)] = x.view(m, channels, height, width)
    return out


def augment_images(images: torch.Tensor, config: AugmentConfig,
                   generator: torch.Generator | None = None) -> torch.Tensor:
    """A randomly varied copy of a batch of images (module docstring).

    Args:
        images: (B, 3, H, W) float in [0, 1].
        config: how much to vary them; with ``enabled`` False the input is returned as it is.
        generator: the source of every random draw (a CPU generator); None: torch's global one.

    Returns:
        (B, 3, H, W) in [0, 1], of the input's dtype and device.

    Raises:
        ValueError: for a batch that is not (B, 3, H, W) floats.
    """
    if images.ndim != 4 or images.shape[1] != 3 or not images.is_floating_point():
        raise ValueError(f"augment_images takes (B, 3, H, W) float images, got {tuple(images.shape)} {images.dtype}")
    if not config.enabled or images.shape[0] == 0:
        return images
    x = _colour_jitter(images, config, generator)
    x = _warp(x, config, generator)
    x = _blur(x, config, generator)
    return x.clamp(0, 1)


def add_state_noise(state: torch.Tensor, std: float, generator: torch.Generator | None = None) -> torch.Tensor:
    """The joint state with Gaussian noise, to make a policy robust to its own tracking errors.

    Args:
        state: (..., state_dim) normalised joint state.
        std: the noise's standard deviation, in the normalised units; 0 returns ``state``.
        generator: the source of the noise (a CPU generator); None: torch's global one.

    Returns:
        The noisy state, of the input's shape, dtype and device.

    Raises:
        ValueError: for a negative ``std``.
    """
    if std < 0:
        raise ValueError(f"the state noise's std must not be negative, got {std}")
    if std == 0:
        return state
    if generator is None:
        return state + std * torch.randn_like(state)
    noise = torch.randn(state.shape, generator=generator, dtype=state.dtype)
    return state + std * noise.to(state.device)
