# populated by the client work
