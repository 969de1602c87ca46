//! Helpers shared by the end-to-end tests (locating the workspace and the packaged FMUs).
