"""Following /rlp/episode (std_msgs/Header): which episode is current, which frames are new.

The publisher (sim_node or driver_node, on /rlp/start) stamps the header when the new scene
is ready and numbers episodes in frame_id; frames stamped before that stamp show the old
scene. A stamp far in the future would make every frame look old, so it is refused.
"""
from .stamps import seconds_ahead, stamp_ns

EPISODE_FRAMES = 256         # frames of a tracing episode (the paper's Algorithm 2), then it ends
EPISODE_MAX_AHEAD_S = 5.0    # clock skew allowed for an /rlp/episode stamp


class FutureEpisode(ValueError):
    """An /rlp/episode stamped too far ahead of this node's clock."""


class EpisodeFollower:

    def __init__(self):
        self.episode_id = None      # frame_id of the latest /rlp/episode
        self.stamp_ns = None        # its stamp: frames before it are stale

    def update(self, msg, now_ns):
        """True when `msg` starts a new episode; FutureEpisode (why) when it is not believed."""
        ahead_s = seconds_ahead(msg.stamp, now_ns)
        if ahead_s > EPISODE_MAX_AHEAD_S:
            # Frames stamped before it would all be dropped: the graph would stall silently.
            raise FutureEpisode(f'ignored /rlp/episode {msg.frame_id!r}: stamped {ahead_s:.1f} s '
                                f'ahead of this node\'s clock (at most {EPISODE_MAX_AHEAD_S:g} s allowed)')
        if msg.frame_id == self.episode_id:
            return False
        self.episode_id, self.stamp_ns = msg.frame_id, stamp_ns(msg.stamp)
        return True

    def is_stale(self, stamp):
        """True for a frame stamped before the current episode began."""
        return self.stamp_ns is not None and stamp_ns(stamp) < self.stamp_ns
