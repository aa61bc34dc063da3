add_subdirectory(nirtrack)
