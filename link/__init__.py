"""The MAVLink boundary (pymavlink): telemetry in, commands and announcements out.

Empty until issue 4. The link never decides strategy; it carries what ``advisor`` decided.
"""
