"""rosbag2 bags with MCAP storage: writer, reader, reindex and player.

``BagWriter`` writes the layout of ``ros2 bag record -s mcap`` (Jazzy); ``BagReader``
reads it back, also from truncated or damaged files (streaming, complete chunks only);
``reindex`` rebuilds a killed recording; ``robian_msgs_py.bag.player`` replays on DDS.
"""

from robian_msgs_py.bag.msgdefs import message_definition, type_hash
from robian_msgs_py.bag.writer import BagWriter

__all__ = ["BagWriter", "message_definition", "type_hash"]
