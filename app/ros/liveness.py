"""Whether an actionlib server is still there: it publishes its goals' status at 5 Hz, and
actionlib keeps the last message; a server that died stops sending them."""

from __future__ import annotations

from typing import Any

import rospy

STATUS_MAX_AGE_S = 2.0  # ten status messages missed


def action_server_alive(client: Any, max_age_s: float = STATUS_MAX_AGE_S) -> bool:
    """``client``: an ``actionlib.SimpleActionClient``."""
    last = client.action_client.last_status_msg
    return last is not None and (rospy.Time.now() - last.header.stamp).to_sec() < max_age_s
