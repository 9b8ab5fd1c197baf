# populated by the proto work
