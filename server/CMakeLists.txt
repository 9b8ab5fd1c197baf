# populated by the server work
