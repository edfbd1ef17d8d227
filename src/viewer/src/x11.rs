//! Reading a window back from the X server (x11rb, core protocol): what the screen
//! shows, not what was rendered, so a test under Xvfb can compare the viewer's window
//! with the offscreen picture. Also finds a top-level window by title, asks it to
//! close (`WM_DELETE_WINDOW`, as a window manager would), and types keys as a user
//! would (the XTEST extension, which Xvfb has).

use x11rb::connection::Connection;
use x11rb::protocol::xproto::{AtomEnum, ClientMessageEvent, ConnectionExt, EventMask, ImageFormat, ImageOrder};
use x11rb::rust_connection::RustConnection;

pub struct XScreen {
    conn: RustConnection,
    root: u32,
    masks: [u32; 3],
    lsb_first: bool,
    bytes_per_pixel: usize,
}

fn err(what: &str, e: impl std::fmt::Display) -> String {
    format!("{what}: {e}")
}

impl XScreen {
    pub fn open(display: &str) -> Result<XScreen, String> {
        let (conn, n) = x11rb::connect(Some(display)).map_err(|e| err(&format!("connect to {display}"), e))?;
        let setup = conn.setup();
        let screen = &setup.roots[n];
        let visual = screen.allowed_depths.iter().flat_map(|d| d.visuals.iter()).find(|v| v.visual_id == screen.root_visual).ok_or("no root visual")?;
        let bits = setup.pixmap_formats.iter().find(|f| f.depth == screen.root_depth).ok_or("no pixmap format for the root depth")?.bits_per_pixel;
        if bits != 32 {
            return Err(format!("{bits} bits per pixel (start Xvfb with -screen 0 WxHx24)"));
        }
        Ok(XScreen {
            root: screen.root,
            masks: [visual.red_mask, visual.green_mask, visual.blue_mask],
            lsb_first: setup.image_byte_order == ImageOrder::LSB_FIRST,
            bytes_per_pixel: 4,
            conn,
        })
    }

    /// The screen's pixels in a rectangle of the root window as RGB8, top row first.
    pub fn rgb(&self, x: i16, y: i16, width: u16, height: u16) -> Result<Vec<u8>, String> {
        let image = self.conn.get_image(ImageFormat::Z_PIXMAP, self.root, x, y, width, height, !0).map_err(|e| err("GetImage", e))?.reply().map_err(|e| err("GetImage", e))?;
        if image.data.len() != width as usize * height as usize * self.bytes_per_pixel {
            return Err(format!("GetImage returned {} bytes for {width}×{height}", image.data.len()));
        }
        let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
        for px in image.data.chunks_exact(self.bytes_per_pixel) {
            let raw = [px[0], px[1], px[2], px[3]];
            let v = if self.lsb_first { u32::from_le_bytes(raw) } else { u32::from_be_bytes(raw) };
            for mask in self.masks {
                rgb.push(((v & mask) >> mask.trailing_zeros()) as u8);
            }
        }
        Ok(rgb)
    }

    fn title_of(&self, window: u32) -> Option<String> {
        let net_wm_name = self.conn.intern_atom(false, b"_NET_WM_NAME").ok()?.reply().ok()?.atom;
        for property in [net_wm_name, AtomEnum::WM_NAME.into()] {
            if let Ok(Ok(r)) = self.conn.get_property(false, window, property, AtomEnum::ANY, 0, 4096).map(|c| c.reply()) {
                if !r.value.is_empty() {
                    return Some(String::from_utf8_lossy(&r.value).into_owned());
                }
            }
        }
        None
    }

    /// The top-level windows whose title contains `part`, with their titles.
    pub fn windows_titled(&self, part: &str) -> Result<Vec<(u32, String)>, String> {
        let tree = self.conn.query_tree(self.root).map_err(|e| err("QueryTree", e))?.reply().map_err(|e| err("QueryTree", e))?;
        Ok(tree.children.into_iter().filter_map(|w| self.title_of(w).filter(|t| t.contains(part)).map(|t| (w, t))).collect())
    }

    /// Give `window` the keyboard focus (as a window manager would), move the pointer to
    /// `(x, y)` on the root window and press and release the key that types `key` (a
    /// lower-case ASCII letter), through XTEST.
    pub fn type_key(&self, window: u32, x: i16, y: i16, key: char) -> Result<(), String> {
        use x11rb::protocol::xproto::{KEY_PRESS_EVENT, KEY_RELEASE_EVENT, MOTION_NOTIFY_EVENT};
        use x11rb::protocol::xtest::ConnectionExt as _;
        use x11rb::wrapper::ConnectionExt as _;
        let setup = self.conn.setup();
        let (min, max) = (setup.min_keycode, setup.max_keycode);
        let map = self.conn.get_keyboard_mapping(min, max - min + 1).map_err(|e| err("GetKeyboardMapping", e))?.reply().map_err(|e| err("GetKeyboardMapping", e))?;
        let per = map.keysyms_per_keycode.max(1) as usize;
        // Latin-1 keysyms are the character's code.
        let keysym = key as u32;
        let code = map.keysyms.chunks(per).position(|syms| syms.first() == Some(&keysym)).ok_or_else(|| format!("no key types {key:?}"))? as u8 + min;
        let fake = |kind: u8, detail: u8| self.conn.xtest_fake_input(kind, detail, x11rb::CURRENT_TIME, self.root, x, y, 0).map_err(|e| err("XTestFakeInput", e));
        self.conn.set_input_focus(x11rb::protocol::xproto::InputFocus::PARENT, window, x11rb::CURRENT_TIME).map_err(|e| err("SetInputFocus", e))?;
        fake(MOTION_NOTIFY_EVENT, 0)?;
        fake(KEY_PRESS_EVENT, code)?;
        fake(KEY_RELEASE_EVENT, code)?;
        self.conn.sync().map_err(|e| err("sync", e))?;
        Ok(())
    }

    /// Drag with the left button from `from` to `to` (root coordinates), through XTEST.
    pub fn drag(&self, from: (i16, i16), to: (i16, i16)) -> Result<(), String> {
        use x11rb::protocol::xproto::{BUTTON_PRESS_EVENT, BUTTON_RELEASE_EVENT, MOTION_NOTIFY_EVENT};
        use x11rb::protocol::xtest::ConnectionExt as _;
        use x11rb::wrapper::ConnectionExt as _;
        let fake = |kind: u8, detail: u8, (x, y): (i16, i16)| self.conn.xtest_fake_input(kind, detail, x11rb::CURRENT_TIME, self.root, x, y, 0).map_err(|e| err("XTestFakeInput", e));
        fake(MOTION_NOTIFY_EVENT, 0, from)?;
        self.conn.sync().map_err(|e| err("sync", e))?;
        std::thread::sleep(std::time::Duration::from_millis(100));
        fake(BUTTON_PRESS_EVENT, 1, from)?;
        self.conn.sync().map_err(|e| err("sync", e))?;
        std::thread::sleep(std::time::Duration::from_millis(100));
        fake(MOTION_NOTIFY_EVENT, 0, to)?;
        self.conn.sync().map_err(|e| err("sync", e))?;
        std::thread::sleep(std::time::Duration::from_millis(100));
        fake(BUTTON_RELEASE_EVENT, 1, to)?;
        self.conn.sync().map_err(|e| err("sync", e))?;
        Ok(())
    }

    /// Ask `window` to close, as a window manager does.
    pub fn request_close(&self, window: u32) -> Result<(), String> {
        let protocols = self.conn.intern_atom(false, b"WM_PROTOCOLS").map_err(|e| err("InternAtom", e))?.reply().map_err(|e| err("InternAtom", e))?.atom;
        let delete = self.conn.intern_atom(false, b"WM_DELETE_WINDOW").map_err(|e| err("InternAtom", e))?.reply().map_err(|e| err("InternAtom", e))?.atom;
        let event = ClientMessageEvent::new(32, window, protocols, [delete, x11rb::CURRENT_TIME, 0, 0, 0]);
        self.conn.send_event(false, window, EventMask::NO_EVENT, event).map_err(|e| err("SendEvent", e))?;
        self.conn.flush().map_err(|e| err("flush", e))?;
        Ok(())
    }
}
