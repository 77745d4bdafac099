//! The picture's colours, one palette for every frame (so an animation needs no
//! colour quantisation: a frame's pixels are indices into it).

/// Palette entries as RGB.
pub const PALETTE: [[u8; 3]; 14] = [
    [236, 241, 247], // SKY
    [122, 104, 86],  // GROUND
    [164, 142, 118], // PILE
    [108, 94, 82],   // FRAGMENT
    [168, 72, 52],   // OVERSIZE
    [226, 168, 34],  // BODY
    [38, 38, 42],    // TYRE
    [196, 134, 24],  // BOOM
    [84, 86, 92],    // BUCKET
    [146, 124, 100], // PAYLOAD
    [200, 32, 32],   // PILE_FORCE
    [36, 92, 196],   // FLOOR_FORCE
    [200, 204, 210], // GAUGE
    [40, 150, 70],   // GAUGE_FILL
];

/// Colour names, as palette indices.
pub mod colour {
    pub const SKY: u8 = 0;
    pub const GROUND: u8 = 1;
    pub const PILE: u8 = 2;
    pub const FRAGMENT: u8 = 3;
    pub const OVERSIZE: u8 = 4;
    pub const BODY: u8 = 5;
    pub const TYRE: u8 = 6;
    pub const BOOM: u8 = 7;
    pub const BUCKET: u8 = 8;
    pub const PAYLOAD: u8 = 9;
    pub const PILE_FORCE: u8 = 10;
    pub const FLOOR_FORCE: u8 = 11;
    pub const GAUGE: u8 = 12;
    pub const GAUGE_FILL: u8 = 13;
}
