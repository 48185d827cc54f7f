//! The files of the static site: the viewer's page (its own assets, made relative so the site
//! works from any folder of any host), the worker and its transport, and the `.wasm`.

/// The name of the module in the site; the worker fetches it from beside itself.
pub const WASM_FILE: &str = "altruist_web.wasm";

/// The viewer's page assets, as `altruist serve` serves them (`altruist_protocol::page`).
pub const VIEWER_ASSETS: [(&str, &str); 3] = [
    ("index.html", altruist_protocol::page::INDEX_HTML),
    ("viewer.js", altruist_protocol::page::VIEWER_JS),
    ("viewer.css", altruist_protocol::page::VIEWER_CSS),
];

/// This crate's own assets: the page's transport and the worker.
pub const WEB_ASSETS: [(&str, &str); 2] = [
    ("altruist-web.js", include_str!("../assets/altruist-web.js")),
    ("altruist-worker.js", include_str!("../assets/altruist-worker.js")),
];

/// The script tag that loads the transport; it must run before the page's scripts.
const TRANSPORT_TAG: &str = "<script src=\"altruist-web.js\"></script>\n";

/// Why the site cannot be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SiteError {
    /// The page has no `<script` tag to load the transport before.
    #[error("the viewer's index.html has no <script> tag: cannot add the worker transport")]
    NoScript,
    /// The bytes given as the module are not WebAssembly.
    #[error("{0} is not a WebAssembly module (it does not start with \\0asm)")]
    NotWasm(String),
}

/// The page for a static host: root-relative `href="/…"` and `src="/…"` made relative, and the
/// transport loaded before the first script.
///
/// ```
/// let page = altruist_web::site::static_index(r#"<link href="/v.css"><script src="/v.js" defer></script>"#).unwrap();
/// assert_eq!(page, "<link href=\"v.css\"><script src=\"altruist-web.js\"></script>\n<script src=\"v.js\" defer></script>");
/// ```
pub fn static_index(html: &str) -> Result<String, SiteError> {
    let relative = html.replace("href=\"/", "href=\"").replace("src=\"/", "src=\"");
    let at = relative.find("<script").ok_or(SiteError::NoScript)?;
    Ok(format!("{}{TRANSPORT_TAG}{}", &relative[..at], &relative[at..]))
}

/// Every file of the site, name and bytes, with `wasm` as the module (`source` names it in an
/// error).
pub fn site_files(wasm: &[u8], source: &str) -> Result<Vec<(&'static str, Vec<u8>)>, SiteError> {
    if !wasm.starts_with(b"\0asm") {
        return Err(SiteError::NotWasm(source.to_string()));
    }
    let mut files = Vec::new();
    for (name, text) in VIEWER_ASSETS {
        let bytes = if name == "index.html" { static_index(text)?.into_bytes() } else { text.as_bytes().to_vec() };
        files.push((name, bytes));
    }
    files.extend(WEB_ASSETS.iter().map(|(name, text)| (*name, text.as_bytes().to_vec())));
    files.push((WASM_FILE, wasm.to_vec()));
    Ok(files)
}
