"""Flashing a controller: build the image (when stale), upload it with the board's real upload
path, wait for the board to come back and prove that it runs the image just built (its `hello`
reports the build id of the build's artifact, build_id.json, tools/build_id.py).

    flow.flash(board, port, ...)     the whole sequence (miura flash)
    boards                            the environments and how each one builds and uploads
    artifact                          the build id artifact next to an image
    avr / gdb_load / pio              the upload paths: avrdude through the Mega's bootloader,
                                      gdb into QEMU's gdb stub, PlatformIO's own upload target
"""
