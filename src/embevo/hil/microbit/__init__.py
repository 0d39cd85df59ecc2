"""embevo on a BBC micro:bit v1: the board program (`board/`), its hex (`firmware`) and
the host's side of the compact protocol mb1 (`link`)."""
