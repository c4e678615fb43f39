"""`miura console`: an interactive session with one controller (session.py keeps the link and the
watchdog, lines.py turns a typed line into a request, completion.py completes it)."""
