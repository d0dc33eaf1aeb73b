"""Salt-and-pepper noise in a camera image is an image fault."""

import numpy as np
import pytest

from bumperlab.bumper.image_checks import frame_image_faults, image_faults
from bumperlab.bumper.monitor import FaultMonitor


def impulse_fraction(image):
    # imported here: the monitor's checks below fail (not error) on the code before it
    from bumperlab.bumper.image_checks import impulse_fraction as fraction

    return fraction(image)


def _scene_image(rng, shape=(480, 640)):
    # smooth shading, hard edges, a saturated lamp and black shadows, sensor noise
    h, w = shape
    img = np.tile(np.linspace(30, 200, w), (h, 1))
    img[100:200, 300:420] = 60
    img[50:80, 50:120] = 255                 # a lamp, several pixels wide
    img[400:, :200] = 0                      # a shadow
    return np.clip(img + rng.normal(0, 4, shape), 0, 255).astype(np.uint8)


def _salt_and_pepper(img, share, rng):
    out = img.copy()
    hit = rng.random(img.shape) < share
    out[hit] = np.where(rng.random(img.shape) < 0.5, 0, 255)[hit]
    return out


def test_a_clean_image_has_no_impulses():
    img = _scene_image(np.random.default_rng(0))
    assert impulse_fraction(img) < 1e-4
    assert image_faults(img) == []


@pytest.mark.parametrize("share", [0.002, 0.01, 0.05])
def test_salt_and_pepper_noise_is_implausible(share):
    rng = np.random.default_rng(1)
    noisy = _salt_and_pepper(_scene_image(rng), share, rng)
    f = image_faults(noisy, name="left")
    assert len(f) == 1 and f[0].startswith("implausible: image 'left' has salt-and-pepper noise")
    # an impulse less than 100 DN from its neighbourhood (salt on bright, pepper on
    # dark areas; here ~1/3 of the image) is not counted
    assert 0.5 * share < impulse_fraction(noisy) <= share
    # the bumper's frame check, with and without a monitor, sees it
    assert frame_image_faults({"left": noisy}) == f
    assert FaultMonitor(frame_rate_hz=25.0).check(0.0, 0.01, images={"left": noisy}) == f


def test_a_few_hot_pixels_are_tolerated():
    from bumperlab.bumper.image_checks import MAX_IMPULSE_FRACTION

    rng = np.random.default_rng(2)
    img = _scene_image(rng)
    few = _salt_and_pepper(img, 0.3 * MAX_IMPULSE_FRACTION, rng)
    assert image_faults(few) == []


def test_float_and_16_bit_images_are_judged_on_their_full_scale():
    rng = np.random.default_rng(3)
    noisy = _salt_and_pepper(_scene_image(rng), 0.01, rng)
    assert len(image_faults(noisy.astype(np.float32) / 255.0)) == 1
    assert len(image_faults(noisy.astype(np.uint16) * 257)) == 1
    clean = _scene_image(rng)
    assert image_faults(clean.astype(np.float32) / 255.0) == []
    assert image_faults(clean.astype(np.uint16) * 257) == []
