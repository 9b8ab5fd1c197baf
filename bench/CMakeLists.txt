# populated by the bench work
