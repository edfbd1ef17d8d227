//! Atlases: per-element data (a vertex's, a centre's, a view-map texel's) laid out as
//! the texels of an EXR image `ATLAS_WIDTH` wide, element `k` at `(k mod W, k div W)`,
//! the last row padded with zeros. Each named channel is one value per element, f32 or
//! u32 (indices). Encoding is deterministic (ZIP16, scan lines in order, one thread), so
//! the same atlas always gives the same bytes.

use std::io::Cursor;

pub const ATLAS_WIDTH: usize = 1024;

#[derive(Debug, Clone, PartialEq)]
pub enum Samples {
    F32(Vec<f32>),
    U32(Vec<u32>),
}

impl Samples {
    fn len(&self) -> usize {
        match self {
            Samples::F32(v) => v.len(),
            Samples::U32(v) => v.len(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Atlas {
    pub elements: usize,
    /// In the order the role lists them.
    pub channels: Vec<(String, Samples)>,
}

/// What a role expects of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    F32,
    U32,
}

fn rows(elements: usize) -> usize {
    elements.div_ceil(ATLAS_WIDTH).max(1)
}

pub fn encode(atlas: &Atlas) -> Result<Vec<u8>, String> {
    use exr::prelude::*;
    let texels = rows(atlas.elements) * ATLAS_WIDTH;
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (name, samples) in &atlas.channels {
        if samples.len() != atlas.elements {
            return Err(format!("channel {name} has {} values for {} elements", samples.len(), atlas.elements));
        }
        let data = match samples {
            Samples::F32(v) => FlatSamples::F32(v.iter().copied().chain(std::iter::repeat(0.0)).take(texels).collect()),
            Samples::U32(v) => FlatSamples::U32(v.iter().copied().chain(std::iter::repeat(0)).take(texels).collect()),
        };
        list.push(AnyChannel::new(name.as_str(), data));
    }
    let encoding = Encoding { compression: Compression::ZIP16, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
    let layer = Layer::new((ATLAS_WIDTH, rows(atlas.elements)), LayerAttributes::default(), encoding, AnyChannels::sort(list));
    let mut bytes = Vec::new();
    Image::from_layer(layer).write().non_parallel().to_buffered(Cursor::new(&mut bytes)).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// The atlas of `elements` elements with exactly the channels `want` (name, kind).
pub fn decode(bytes: &[u8], elements: usize, want: &[(String, Kind)]) -> Result<Atlas, String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("not a readable EXR: {e}"))?;
    let layer = image.layer_data;
    if layer.size.0 != ATLAS_WIDTH || layer.size.1 != rows(elements) {
        return Err(format!("is {} × {} texels; {elements} elements need {ATLAS_WIDTH} × {}", layer.size.0, layer.size.1, rows(elements)));
    }
    if layer.channel_data.list.len() != want.len() {
        let names: Vec<String> = layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
        return Err(format!("has channels {names:?}; expected exactly {:?}", want.iter().map(|w| &w.0).collect::<Vec<_>>()));
    }
    let mut channels = Vec::with_capacity(want.len());
    for (name, kind) in want {
        let found = layer.channel_data.list.iter().find(|c| c.name.to_string() == *name).ok_or_else(|| format!("has no channel {name}"))?;
        let samples = match (kind, &found.sample_data) {
            (Kind::F32, FlatSamples::F32(v)) => Samples::F32(v[..elements].to_vec()),
            (Kind::U32, FlatSamples::U32(v)) => Samples::U32(v[..elements].to_vec()),
            _ => return Err(format!("channel {name} is not {kind:?}")),
        };
        channels.push((name.clone(), samples));
    }
    Ok(Atlas { elements, channels })
}
