//! The rendering every pipeline shares and no pipeline owns: the figure engine ([`draw`]: panels,
//! axes, ticks, clipping, workspaces), the figures' sizes, styles, builders and parallel
//! SVG/PNG writing ([`figure`]), the HTML frame of every report ([`html`]) and the terminal's
//! text tables and number formats ([`text`]). A pipeline describes its figures, pages and
//! tables; this module draws and writes them.

pub mod draw;
pub mod figure;
pub mod html;
pub mod text;
