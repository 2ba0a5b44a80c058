# can_bridge: see README.md
