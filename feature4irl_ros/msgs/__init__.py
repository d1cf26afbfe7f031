"""Message layer: the rosbags typestore of msg_defs/ and conversions between messages and core objects."""
