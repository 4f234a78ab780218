# The pre-commit hook of circlesub (https://pre-commit.com). It runs `circlesub goldens`:
# every refine and smooth command line of the manifest circlesub-goldens.yaml with
# --check, and fails naming each golden file that would change. README.md shows the
# config to copy; docs/commands.md#goldens the manifest.
- id: circlesub-goldens
  name: circlesub goldens
  description: Check that the golden files listed in circlesub-goldens.yaml are current.
  entry: circlesub goldens
  language: python
  pass_filenames: false
  require_serial: true
