//! A C3D writer for the tests (`c3dio`): markers and analog channels in, the file's bytes
//! out. Included by path by the tests that need C3D files.
#![allow(dead_code)]

use c3dio::analog::AnalogOffset;
use c3dio::prelude::*;
use c3dio::{ForcePlatform, ForcePlatformCorners, ForcePlatformOrigin, ForcePlatformType};

/// A marker's label and, per frame, its coordinates and residual.
pub type Marker = (String, Vec<([f32; 3], f32)>);

/// Markers (label, per-frame [x, y, z] and residual) and analog channels (label, unit,
/// samples at `per_frame` × `point_rate`).
pub struct Trial {
    /// POINT:RATE, Hz.
    pub point_rate: f32,
    /// Analog samples per channel per marker frame.
    pub per_frame: u16,
    /// The markers.
    pub markers: Vec<Marker>,
    /// POINT:UNITS.
    pub point_units: &'static str,
    /// The analog channels: label, ANALOG:UNITS entry, samples.
    pub analog: Vec<(String, String, Vec<f64>)>,
    /// The header's first frame (1-based).
    pub first_frame: u16,
    /// `None`: float storage; `Some((point scale, analog scale))`: 16-bit integers, a
    /// coordinate stored as round(x / point scale), an analog value as round(v / analog
    /// scale).
    pub integer: Option<(f32, f32)>,
}

impl Trial {
    /// The marker frames.
    pub fn frames(&self) -> usize {
        match self.markers.first() {
            Some((_, m)) => m.len(),
            None => self.analog[0].2.len() / self.per_frame as usize,
        }
    }

    /// The C3D file's bytes, written by c3dio.
    pub fn bytes(&self) -> Vec<u8> {
        self.bytes_with_plates(Vec::new())
    }

    /// The file's bytes with the force plates `plates` in its FORCE_PLATFORM parameters
    /// (their channels numbered from 1 in the order of [`Trial::analog`]).
    pub fn bytes_with_plates(&self, plates: Vec<ForcePlatform>) -> Vec<u8> {
        let frames = self.frames();
        let mut c = C3d::new();
        c.points.points = grid::Grid::new(frames, self.markers.len());
        for (j, (_, samples)) in self.markers.iter().enumerate() {
            for (i, (p, r)) in samples.iter().enumerate() {
                let mut point = MarkerPoint::new(p[0], p[1], p[2]);
                point.residual = *r;
                c.points.points[i][j] = point;
            }
        }
        c.points.labels = self.markers.iter().map(|m| m.0.clone()).collect();
        c.points.descriptions = vec![String::new(); self.markers.len()];
        let mut units = [' '; 4];
        for (i, ch) in self.point_units.chars().take(4).enumerate() {
            units[i] = ch;
        }
        c.points.units = units;
        c.points.frame_rate = self.point_rate;
        c.points.scale_factor = 1.0;
        if let Some((scale, _)) = self.integer {
            c.points.format = c3dio::DataFormat::Integer;
            c.points.scale_factor = scale;
        }
        c.points.first_frame = self.first_frame;
        c.points.last_frame = self.first_frame + frames as u16 - 1;
        let n = self.per_frame as usize;
        let channels = self.analog.len();
        c.analog.analog = grid::Grid::new(frames * n, channels);
        for (j, (_, _, samples)) in self.analog.iter().enumerate() {
            for (i, &v) in samples.iter().enumerate().take(frames * n) {
                c.analog.analog[i][j] = v;
            }
        }
        c.analog.labels = self.analog.iter().map(|a| a.0.clone()).collect();
        c.analog.descriptions = vec![String::new(); channels];
        c.analog.units = self.analog.iter().map(|a| a.1.clone()).collect();
        c.analog.scales = vec![self.integer.map_or(1.0, |(_, a)| a); channels];
        c.analog.offset = AnalogOffset::Signed(vec![0; channels]);
        c.analog.gen_scale = 1.0;
        c.analog.rate = self.point_rate * self.per_frame as f32;
        c.analog.samples_per_channel_per_frame = self.per_frame;
        c.analog.samples_per_frame = self.per_frame * channels as u16;
        c.analog.bits = 16;
        c.forces.force_platforms = plates;
        for g in [
            "POINT",
            "ANALOG",
            "FORCE_PLATFORM",
            "EVENT",
            "EVENT_CONTEXT",
            "MANUFACTURER",
            "SEG",
            "TRIAL",
        ] {
            c.parameters.insert_group(g, String::new());
        }
        let dir = tempfile::tempdir().expect("temporary folder");
        let path = dir.path().join("trial.c3d");
        c.write_path(path.clone()).expect("c3dio writes the trial");
        std::fs::read(&path).expect("written")
    }
}

/// A type-2 force plate: its analog channels (1-based numbers) for Fx, Fy, Fz, Mx, My, Mz,
/// ORIGIN (a, b, c) and the four CORNERS in the lab (POINT:UNITS).
pub fn type2_plate(channels: [u8; 6], origin: [f32; 3], corners: [[f32; 3]; 4]) -> ForcePlatform {
    let mut all = [0u8; 8];
    all[..6].copy_from_slice(&channels);
    let mut o = ForcePlatformOrigin::new();
    *o = origin;
    let mut c = ForcePlatformCorners::new();
    *c = corners;
    ForcePlatform {
        plate_type: ForcePlatformType::Type2,
        corners: c,
        origin: o,
        channels: all,
        cal_matrix: None,
    }
}
