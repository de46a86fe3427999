//! Choosing the JPEG quality by looking: encodes a leaf stage and a petal of a species at
//! several qualities and writes, per image, a strip of 4×-magnified 96² crops (PNG original
//! first, then each JPEG quality, then `--compress`'s WebP) with the bytes of each, into the
//! given folder:
//! `cargo run --release --example texture_quality -- tulip /tmp/look`.
use florigen::texture::{self, Encoding};
use image::{imageops, RgbImage};

const QUALITIES: [u8; 4] = [60, 75, 85, 95];
const CROP: u32 = 96;
const ZOOM: u32 = 4;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let species = args.get(1).map_or("tulip", String::as_str);
    let out = std::path::PathBuf::from(args.get(2).map_or("/tmp", String::as_str));
    let table =
        florigen::species::load(&std::path::Path::new("species").join(format!("{species}.json")))
            .expect("species table");
    let structure = florigen::leaves::structure(table.seed, florigen::leaves::HALF_SIZE);
    let leaf =
        florigen::leaves::stage_texture(&structure, florigen::leaves::STAGES[2], &table.leaves);
    let petal = texture::petal(&table.flower.whorls[0].color, table.seed);
    for (name, image) in [("leaf-autumn", leaf), ("petal-0", petal)] {
        let crop = imageops::crop_imm(&image, image.width() / 3, image.height() / 3, CROP, CROP)
            .to_image();
        let mut strip = RgbImage::new(CROP * ZOOM * (2 + QUALITIES.len() as u32), CROP * ZOOM);
        let big = |img: &RgbImage| {
            imageops::resize(img, CROP * ZOOM, CROP * ZOOM, imageops::FilterType::Nearest)
        };
        imageops::replace(&mut strip, &big(&crop), 0, 0);
        let mut sizes = Vec::new();
        for (k, &q) in QUALITIES.iter().enumerate() {
            let mut jpeg = Vec::new();
            image
                .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(
                    &mut jpeg, q,
                ))
                .unwrap();
            sizes.push(format!("q{q} {} B", jpeg.len()));
            let decoded = image::load_from_memory(&jpeg).unwrap().to_rgb8();
            let c = imageops::crop_imm(&decoded, image.width() / 3, image.height() / 3, CROP, CROP)
                .to_image();
            imageops::replace(
                &mut strip,
                &big(&c),
                (CROP * ZOOM * (k as u32 + 1)) as i64,
                0,
            );
        }
        let webp = Encoding {
            webp: Some(texture::DEFAULT_WEBP_QUALITY),
            ..Default::default()
        };
        let packed = texture::encode(&image, &webp).unwrap();
        let decoded = webp::Decoder::new(&packed.bytes)
            .decode()
            .map(|d| RgbImage::from_raw(d.width(), d.height(), d.to_vec()).unwrap())
            .expect("WebP decodes");
        let c = imageops::crop_imm(&decoded, image.width() / 3, image.height() / 3, CROP, CROP)
            .to_image();
        let last = CROP * ZOOM * (QUALITIES.len() as u32 + 1);
        imageops::replace(&mut strip, &big(&c), last as i64, 0);
        sizes.push(format!("{} {} B", packed.mime, packed.bytes.len()));
        let chosen = texture::encode(&image, &Encoding::default()).unwrap();
        let path = out.join(format!("{species}-{name}.png"));
        strip.save(&path).unwrap();
        println!(
            "{}: {}; default encoding {} {} B",
            path.display(),
            sizes.join(", "),
            chosen.mime,
            chosen.bytes.len()
        );
    }
}
