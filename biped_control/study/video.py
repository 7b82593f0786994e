"""A headless rendering of a walk: PyBullet's TinyRenderer (no display, no GPU) to a GIF.

`render_walk` runs the `walk` scenario in-process (tracking + the fuzzy compensator by default)
and grabs a frame every `every` control periods from a camera that follows the pelvis; the main
job's GIF is its `fuzzy_posture` slope walk with a `FrameGrabber` (`jobs.TrialJob.video`).
"""

from pathlib import Path
from typing import List, Optional, Sequence

from biped_control.gait import scenarios
from biped_control.study import cases as study
from biped_control.study.garic_trials import CompensatorHook
from biped_control.study.trials import run_trial
from biped_sim.physics.sim_config import SimConfig
import numpy as np
import pybullet


class FrameGrabber:
    """Trial observer: an RGB frame of the robot every `every` control periods."""

    def __init__(self, width: int = 320, height: int = 240, every: int = 20):
        """Frames of width x height pixels; at a 2 ms period, every = 20 gives 25 fps."""
        self.width, self.height, self.every = width, height, every
        self.frames: List[np.ndarray] = []
        self._calls = 0

    def __call__(self, sim) -> None:
        """Grab a frame if it is time to."""
        self._calls += 1
        if (self._calls - 1) % self.every:
            return
        c = sim.client
        base = np.array(c.getBasePositionAndOrientation(sim.robot_id)[0])
        view = c.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[base[0], base[1], 0.75], distance=3.2, yaw=50.0, pitch=-15.0,
            roll=0.0, upAxisIndex=2)
        proj = c.computeProjectionMatrixFOV(fov=50.0, aspect=self.width / self.height,
                                            nearVal=0.05, farVal=20.0)
        _, _, rgba, _, _ = c.getCameraImage(self.width, self.height, view, proj,
                                            renderer=pybullet.ER_TINY_RENDERER)
        self.frames.append(np.reshape(np.asarray(rgba, np.uint8),
                                      (self.height, self.width, 4))[:, :, :3])

    def fps(self, control_period_s: float) -> float:
        """Return the frame rate of the sim time the frames show [1/s]."""
        return 1.0 / (self.every * control_period_s)

    def save_gif(self, path: Path, fps: float) -> Path:
        """Write the frames as an animated GIF (Pillow) and return its path."""
        from PIL import Image
        if not self.frames:
            raise ValueError('no frames were grabbed')
        path.parent.mkdir(parents=True, exist_ok=True)
        images = [Image.fromarray(f) for f in self.frames]
        images[0].save(path, save_all=True, append_images=images[1:],
                       duration=int(round(1000.0 / fps)), loop=0)
        return path


def render_walk(path: Path, slope_deg: Sequence[float] = (3.0, 2.0), steps: int = 10,
                case: str = 'fuzzy', every: int = 20,
                weights: Optional[Path] = None) -> Path:
    """Render a `walk` of `steps` steps on the slope under `case` to the GIF `path`."""
    sc = scenarios.build('walk', steps=steps, slope_sagittal_deg=slope_deg[0],
                         slope_frontal_deg=slope_deg[1])
    comp = study.make_compensator(case, study.load_rules(), 0, weights)
    grabber = FrameGrabber(every=every)
    run_trial(sc, slope=tuple(slope_deg), observer=grabber,
              compensator=CompensatorHook.for_trial(comp, sc.gait) if comp else None)
    return grabber.save_gif(Path(path), grabber.fps(SimConfig().control_period_s))
