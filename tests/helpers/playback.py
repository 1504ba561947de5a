"""Reading a playback scene back: one animated property, frame by frame."""

import numpy as np

from rearimpact.io import playback


def frames(scene, name, prop):
    """Per-frame values of animated property ``prop`` of node ``name`` (a path under the root)."""
    key = tuple(p for p in f"{playback.ROOT}/{name}".split("/") if p)
    for clip_path, clip in scene.animation.clips.items():
        if clip_path.entries == key:
            return np.array(clip.tracks[prop].values)
    raise KeyError(name)
