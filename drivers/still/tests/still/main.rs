//! vilcap-still's integration tests: one binary (linking stays cheap). Fixtures are made
//! by the same library functions as `vilcap-still-fixtures`, into temporary folders.

mod support;

mod camera;
mod decode;
mod folder;
mod matching;
mod refusals;
