//! From a BOP split directory to training and evaluation samples.
//!
//! Entry points: [`object_ids`] (the objects a dataset shows), [`default_r_n_m`] (the reference's
//! normalisation radius for a set of objects), [`load_samples`] (every usable crop, with the
//! skipped ones counted by reason), [`load_one_sample`] (the crop `gpsym predict` runs on).

use std::collections::BTreeMap;
use std::path::Path;

use super::Sample;
use super::objects::ObjectSet;
use crate::bop::BopDataset;
use crate::data::{CropOptions, crops_for_image, load_crops};
use crate::error::{Error, Result};

/// Usable crops and the count of skipped instances per reason.
#[derive(Debug, Clone, Default)]
pub struct SampleSet {
    /// The crops, sorted by (scene, image, gt index).
    pub samples: Vec<Sample>,
    /// Skipped instances per reason (empty masks, too few depth points, …).
    pub skipped: BTreeMap<String, usize>,
}

/// The sorted ids of every object annotated in the dataset.
pub fn object_ids(dataset: &BopDataset) -> Vec<u32> {
    let mut ids: Vec<u32> = dataset
        .images()
        .iter()
        .flat_map(|r| r.gts.iter().map(|g| g.obj_id))
        .collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

/// The reference's r_n: 0.10 m (T-LESS) when every object fits in a 0.2 m ball, else 0.15 m
/// (YCB-V), so that the normalised points of every object lie in the unit ball.
pub fn default_r_n_m(objects: &ObjectSet) -> f64 {
    let max_d = objects
        .objects
        .iter()
        .map(|o| o.diameter_m)
        .fold(0.0, f64::max);
    if max_d <= 0.2 { 0.10 } else { 0.15 }
}

/// The crop options a run with `resolution` and `r_n_m` uses.
pub fn crop_options(resolution: usize, r_n_m: f64) -> CropOptions {
    CropOptions {
        resolution,
        r_n_m,
        ..CropOptions::default()
    }
}

/// Every usable crop of `obj_ids` in the split directory `dir`.
pub fn load_samples(dir: &Path, obj_ids: &[u32], opts: &CropOptions) -> Result<SampleSet> {
    let dataset = BopDataset::open(dir)?;
    let set = load_crops(&dataset, Some(obj_ids), opts)?;
    Ok(SampleSet {
        samples: set.crops,
        skipped: set.skipped,
    })
}

/// The crop of instance `gt_index` of image `im_id` in scene `scene_id`.
pub fn load_one_sample(
    dir: &Path,
    scene_id: u32,
    im_id: u32,
    gt_index: u32,
    opts: &CropOptions,
) -> Result<Sample> {
    let dataset = BopDataset::open(dir)?;
    let record = dataset
        .images()
        .iter()
        .find(|r| r.scene_id == scene_id && r.im_id == im_id)
        .ok_or_else(|| Error::File {
            path: dir.to_path_buf(),
            message: format!("no image {im_id} in scene {scene_id}"),
        })?;
    let gt = record
        .gts
        .iter()
        .find(|g| g.gt_index == gt_index as usize)
        .ok_or_else(|| Error::File {
            path: record.scene_dir.clone(),
            message: format!("image {im_id} has no object at gt index {gt_index}"),
        })?;
    let crops = crops_for_image(&dataset, record, Some(&[gt.obj_id]), opts)?;
    crops
        .into_iter()
        .flatten()
        .find(|c| c.gt_index == gt_index as usize)
        .ok_or_else(|| {
            Error::Training(format!(
                "scene {scene_id} image {im_id} gt {gt_index}: the instance gives no usable crop \
             (empty mask or too few depth points)"
            ))
        })
}
