"""The command protocol on the host side: constants generated from protocol/commands.toml,
error codes, the CAN codec and JSON Schema validation of messages."""
