pretouch_add_subdirectories(DEPTH 2)
