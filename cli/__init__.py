"""circlesub's command line: readers, config, writers and the click commands."""
