//! One text message from a page, through the viewer's command parser: it never panics, what it
//! accepts passes its own range checks, and what it refuses is said in at most 1,024 characters.
#![no_main]

use altruist_viewer::Caps;
use altruist_viewer::protocol::Command;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let caps = Caps::default();
    let text = String::from_utf8_lossy(data);
    match Command::parse(&text, &caps) {
        Ok(command) => assert!(command.validate(&caps).is_ok(), "{command:?}"),
        Err(e) => {
            let message = e.to_string();
            let chars = message.chars().count();
            assert!(chars <= 1024, "{chars} characters: {message}");
            assert!(!e.code().is_empty());
        }
    }
});
