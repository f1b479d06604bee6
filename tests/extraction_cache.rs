//! The content-addressed extraction cache (`cosim::archive`, `ExtractOptions::cache`): an
//! archive is extracted once per content and reused, by another open in this process and by
//! other processes; a damaged cached folder is found out and rebuilt; the cache folder is
//! private (0700); a cache folder that is not ours is not used.

mod support;

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

use cosim::Fmu;
use cosim::archive::{self, ExtractOptions};
use support::Scratch;

fn options(scratch: &Scratch) -> ExtractOptions {
    ExtractOptions {
        cache: Some(scratch.path().join("cache")),
        ..scratch.options(1 << 30, 100)
    }
}

fn cached_folders(cache: &Path) -> Vec<String> {
    archive::cache_entries(cache)
        .expect("list the cache")
        .into_iter()
        .map(|(p, _)| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn an_archive_is_extracted_once_and_reused() {
    let scratch = Scratch::new();
    let fmu = support::fake_fmu(scratch.path());
    let options = options(&scratch);
    let cache = options.cache.clone().unwrap();
    let first = archive::extract_with(&fmu, &options).expect("first");
    assert!(first.is_cached());
    let folder = first.path().to_path_buf();
    assert_eq!(cached_folders(&cache).len(), 1);
    assert_eq!(
        fs::metadata(&cache).unwrap().permissions().mode() & 0o777,
        0o700
    );
    let marker = fs::metadata(folder.join("binaries/linux64/Fake.so"))
        .unwrap()
        .modified()
        .unwrap();
    // The same content under another name: the same folder, nothing written again.
    let copy = scratch.path().join("Copy.fmu");
    fs::copy(&fmu, &copy).unwrap();
    let second = archive::extract_with(&copy, &options).expect("second");
    assert_eq!(second.path(), folder);
    assert_eq!(
        fs::metadata(folder.join("binaries/linux64/Fake.so"))
            .unwrap()
            .modified()
            .unwrap(),
        marker
    );
    // Dropping either leaves the cache as it is; nothing went to the temporary folder.
    drop(first);
    drop(second);
    assert!(folder.join("modelDescription.xml").is_file());
    assert!(
        fs::read_dir(scratch.extract_dir())
            .unwrap()
            .next()
            .is_none(),
        "a cached extraction wrote into the temporary folder"
    );
    // Two FMUs opened from the one cached folder run side by side.
    let a = Fmu::open_with(&fmu, &options).expect("open a");
    let b = Fmu::open_with(&copy, &options).expect("open b");
    let log = cosim::LogCollector::new();
    let _ia = a
        .instantiate("a", false, log.sink())
        .expect("instantiate a");
    let _ib = b
        .instantiate("b", false, log.sink())
        .expect("instantiate b");
}

#[test]
fn other_content_gets_its_own_folder() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let fmu = support::fake_fmu(scratch.path());
    let other = scratch.path().join("Other.fmu");
    let md = support::fake_model_description("2.0", "Fake", support::FAKE_GUID)
        .replace("modelName=\"Fake\"", "modelName=\"Other\"");
    support::write_files_zip(
        &other,
        &support::fake_fmu_files(&md, Some(&support::fake_library(&[]))),
    );
    let a = archive::extract_with(&fmu, &options).unwrap();
    let b = archive::extract_with(&other, &options).unwrap();
    assert_ne!(a.path(), b.path());
    assert_eq!(cached_folders(options.cache.as_deref().unwrap()).len(), 2);
}

#[test]
fn a_damaged_cached_folder_is_rebuilt() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let fmu = support::fake_fmu(scratch.path());
    let folder = archive::extract_with(&fmu, &options)
        .unwrap()
        .path()
        .to_path_buf();
    let md = folder.join("modelDescription.xml");
    let good = fs::read(&md).unwrap();
    // Same size, other bytes: only the CRC-32 tells.
    let mut bad = good.clone();
    bad[10] ^= 0x20;
    fs::write(&md, &bad).unwrap();
    let again = archive::extract_with(&fmu, &options).unwrap();
    assert_eq!(again.path(), folder);
    assert_eq!(
        fs::read(&md).unwrap(),
        good,
        "the damaged file was not rebuilt"
    );
    // A missing file too.
    fs::remove_file(folder.join("resources/data.txt")).unwrap();
    let again = archive::extract_with(&fmu, &options).unwrap();
    assert!(again.path().join("resources/data.txt").is_file());
}

#[test]
fn a_cache_folder_others_may_write_is_made_private_or_not_used() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let cache = options.cache.clone().unwrap();
    fs::create_dir_all(&cache).unwrap();
    fs::set_permissions(&cache, fs::Permissions::from_mode(0o777)).unwrap();
    let fmu = support::fake_fmu(scratch.path());
    let extracted = archive::extract_with(&fmu, &options).unwrap();
    // We own it, so it is made private first and then used.
    assert!(extracted.is_cached());
    assert_eq!(
        fs::metadata(&cache).unwrap().permissions().mode() & 0o777,
        0o700
    );
    // A file where the folder should be: no cache, a temporary folder instead.
    let not_a_dir = scratch.path().join("file-cache");
    fs::write(&not_a_dir, b"x").unwrap();
    let options = ExtractOptions {
        cache: Some(not_a_dir),
        ..options
    };
    let extracted = archive::extract_with(&fmu, &options).unwrap();
    assert!(!extracted.is_cached());
    assert!(extracted.path().starts_with(scratch.extract_dir()));
}

#[test]
fn clearing_the_cache_removes_every_folder() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let cache = options.cache.clone().unwrap();
    let fmu = support::fake_fmu(scratch.path());
    drop(archive::extract_with(&fmu, &options).unwrap());
    assert_eq!(cached_folders(&cache).len(), 1);
    assert!(archive::cache_entries(&cache).unwrap()[0].1 > 0);
    assert!(archive::clear_cache(&cache).unwrap() >= 1);
    assert!(cached_folders(&cache).is_empty());
}

#[test]
fn concurrent_opens_of_the_same_content_agree() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let fmu = support::fake_fmu(scratch.path());
    let paths: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| archive::extract_with(&fmu, &options).unwrap()))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap().path().to_path_buf())
            .collect()
    });
    assert!(paths.windows(2).all(|w| w[0] == w[1]), "{paths:?}");
    assert_eq!(cached_folders(options.cache.as_deref().unwrap()).len(), 1);
}

#[test]
fn rise_cosim_cache_shows_and_clears_the_cache() {
    let scratch = Scratch::new();
    let fmu = support::fake_fmu(scratch.path());
    let cache = scratch.path().join("cli-cache");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_rise-cosim"))
            .args(args)
            .env("COSIM_CACHE_DIR", &cache)
            .current_dir(scratch.path())
            .output()
            .expect("run rise-cosim")
    };
    let out = scratch.path().join("o.csv");
    let sim = [
        "simulate",
        fmu.to_str().unwrap(),
        "--stop-time",
        "1",
        "-o",
        out.to_str().unwrap(),
    ];
    assert!(run(&sim).status.success());
    assert!(run(&sim).status.success());
    assert_eq!(
        cached_folders(&cache).len(),
        1,
        "extracted once for two runs"
    );
    let shown = String::from_utf8_lossy(&run(&["cache"]).stdout).into_owned();
    assert!(
        shown.contains("1 extracted archives") && shown.contains(&cached_folders(&cache)[0]),
        "{shown}"
    );
    // Each entry names the archive it came from, with its size and time.
    let size = fs::metadata(&fmu).unwrap().len();
    let from = format!(
        "    from {} ({size} bytes, modified ",
        fs::canonicalize(&fmu).unwrap().display()
    );
    assert!(
        shown.contains(&from) && shown.contains(" UTC, extracted "),
        "{shown}"
    );
    // The origin sits beside the folder, and goes with it.
    let source = cache.join(format!("{}.source", cached_folders(&cache)[0]));
    assert!(source.is_file());
    let cleared = run(&["cache", "--clear"]);
    assert!(cleared.status.success());
    assert!(cached_folders(&cache).is_empty());
    assert!(!source.exists(), "the origin outlived its folder");
    // COSIM_CACHE_DIR="" turns the cache off.
    let off = std::process::Command::new(env!("CARGO_BIN_EXE_rise-cosim"))
        .args(sim)
        .env("COSIM_CACHE_DIR", "")
        .current_dir(scratch.path())
        .output()
        .unwrap();
    assert!(off.status.success());
    assert!(cached_folders(&cache).is_empty());
}

/// A stored (uncompressed) archive of `files`, its bytes: two such archives of files with
/// the same names and lengths have the same size, whatever the bytes.
fn stored_zip(files: &[(String, Vec<u8>)]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    let mut zip = zip::ZipWriter::new(&mut out);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .last_modified_time(zip::DateTime::default());
    for (name, data) in files {
        zip.start_file(name.as_str(), options).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
    out.into_inner()
}

#[test]
fn a_second_open_uses_the_stat_index_and_a_rewrite_in_place_is_seen() {
    use std::os::unix::fs::MetadataExt;
    let scratch = Scratch::new();
    let options = options(&scratch);
    let md = support::fake_model_description("2.0", "Fake", support::FAKE_GUID);
    let mut files = support::fake_fmu_files(&md, Some(&support::fake_library(&[])));
    let fmu = scratch.path().join("Fake.fmu");
    fs::write(&fmu, stored_zip(&files)).unwrap();

    let first = archive::extract_with(&fmu, &options).unwrap();
    assert!(!first.found_by_stat(), "nothing recorded yet");
    let second = archive::extract_with(&fmu, &options).unwrap();
    assert!(
        second.found_by_stat(),
        "the unchanged archive was read again"
    );
    assert_eq!(second.path(), first.path());

    // The same names and lengths, other bytes: rewritten in place (same inode), then its
    // mtime put back. Size, mtime and inode are what they were; only ctime tells.
    let (data_file, data) = files
        .iter_mut()
        .find(|(n, _)| n == "resources/data.txt")
        .unwrap();
    assert_eq!(data_file, "resources/data.txt");
    for b in data.iter_mut().filter(|b| b.is_ascii_lowercase()) {
        *b = b.to_ascii_uppercase();
    }
    let new_text = data.clone();
    let bytes = stored_zip(&files);
    let before = fs::metadata(&fmu).unwrap();
    assert_eq!(bytes.len() as u64, before.len());
    {
        use std::io::{Seek, Write};
        let mut f = fs::OpenOptions::new().write(true).open(&fmu).unwrap();
        f.seek(std::io::SeekFrom::Start(0)).unwrap();
        f.write_all(&bytes).unwrap();
        f.set_modified(before.modified().unwrap()).unwrap();
    }
    let after = fs::metadata(&fmu).unwrap();
    assert_eq!(
        (after.ino(), after.len(), after.modified().unwrap()),
        (before.ino(), before.len(), before.modified().unwrap())
    );
    let third = archive::extract_with(&fmu, &options).unwrap();
    assert!(!third.found_by_stat());
    assert_ne!(third.path(), first.path(), "the old content's folder");
    assert_eq!(
        fs::read(third.path().join("resources/data.txt")).unwrap(),
        new_text
    );
    // And the new stamp is recorded in its turn.
    let fourth = archive::extract_with(&fmu, &options).unwrap();
    assert!(fourth.found_by_stat());
    assert_eq!(fourth.path(), third.path());
}

#[test]
fn a_damaged_file_is_seen_by_its_stamp_without_reading_the_archive() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let fmu = support::fake_fmu(scratch.path());
    archive::extract_with(&fmu, &options).unwrap();
    let cached = archive::extract_with(&fmu, &options).unwrap();
    assert!(cached.found_by_stat());
    let data = cached.path().join("resources/data.txt");
    let good = fs::read(&data).unwrap();
    let mut bad = good.clone();
    bad[0] ^= 0x20;
    fs::write(&data, &bad).unwrap();
    let again = archive::extract_with(&fmu, &options).unwrap();
    assert!(!again.found_by_stat(), "a written file kept its stamp");
    assert_eq!(fs::read(&data).unwrap(), good);
}

#[test]
fn only_this_platforms_binaries_are_extracted() {
    let scratch = Scratch::new();
    let md = support::fake_model_description("2.0", "Fake", support::FAKE_GUID);
    let mut files = support::fake_fmu_files(&md, Some(&support::fake_library(&[])));
    // Another platform's binaries, large enough that inflating them would show: 4 MB.
    let other: Vec<u8> = (0..4u32 << 20)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    files.push(("binaries/win64/Fake.dll".to_owned(), other));
    files.push((
        "binaries/darwin64/Fake.dylib".to_owned(),
        b"mach-o".to_vec(),
    ));
    let fmu = scratch.path().join("Multi.fmu");
    support::write_files_zip(&fmu, &files);
    let this = cosim::fmu::platform_folders()[0];
    for cache in [true, false] {
        let options = if cache {
            options(&scratch)
        } else {
            scratch.options(1 << 30, 100)
        };
        let opened = Fmu::open_with(&fmu, &options).expect("open");
        let root = opened.unpacked_dir();
        assert!(root.join(format!("binaries/{this}/Fake.so")).is_file());
        assert!(root.join("resources/data.txt").is_file());
        assert!(root.join("modelDescription.xml").is_file());
        let mut platforms: Vec<String> = fs::read_dir(root.join("binaries"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        platforms.sort();
        assert_eq!(platforms, [this], "cache: {cache}");
    }
    // The whole archive when asked for it: another folder of the cache.
    let options = options(&scratch);
    let all = archive::extract_with(&fmu, &options).unwrap();
    assert!(all.path().join("binaries/win64/Fake.dll").is_file());
    let selected = Fmu::open_with(&fmu, &options).unwrap();
    assert_ne!(all.path(), selected.unpacked_dir());
}

/// An archive holding archives, as an SSP holds its components: `SystemStructure.ssd`,
/// `resources/Stored.fmu` stored without compression (as fmu-pack writes an SSP) and
/// `resources/Deflated.fmu` compressed.
fn archive_of_archives(fmu: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    let mut zip = zip::ZipWriter::new(&mut out);
    let with = |method| {
        zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .last_modified_time(zip::DateTime::default())
    };
    for (name, method) in [
        ("SystemStructure.ssd", zip::CompressionMethod::Deflated),
        ("resources/Stored.fmu", zip::CompressionMethod::Stored),
        ("resources/Deflated.fmu", zip::CompressionMethod::Deflated),
    ] {
        zip.start_file(name, with(method)).unwrap();
        let data: &[u8] = if name.ends_with(".ssd") {
            b"<ssd/>"
        } else {
            fmu
        };
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
    out.into_inner()
}

#[test]
fn a_stored_archive_inside_another_is_read_in_place() {
    let scratch = Scratch::new();
    let options = options(&scratch);
    let md = support::fake_model_description("2.0", "Fake", support::FAKE_GUID);
    let files = support::fake_fmu_files(&md, Some(&support::fake_library(&[])));
    let fmu_bytes = stored_zip(&files);
    let outer = scratch.path().join("System.ssp");
    fs::write(&outer, archive_of_archives(&fmu_bytes)).unwrap();
    let alone = scratch.path().join("Alone.fmu");
    fs::write(&alone, &fmu_bytes).unwrap();

    // The stored component stays in the archive; the compressed one is written out.
    let ssp =
        archive::extract_selected(&outer, &options, archive::Selection::LeavingStoredFmus).unwrap();
    let stored = Path::new("resources/Stored.fmu");
    assert_eq!(ssp.left_in_archive(), [stored.to_path_buf()]);
    assert!(ssp.path().join("SystemStructure.ssd").is_file());
    assert!(ssp.path().join("resources/Deflated.fmu").is_file());
    assert!(!ssp.path().join(stored).exists());
    // Found again through the stat index, with the same entries left.
    let again =
        archive::extract_selected(&outer, &options, archive::Selection::LeavingStoredFmus).unwrap();
    assert!(again.found_by_stat());
    assert_eq!(again.left_in_archive(), ssp.left_in_archive());

    // Read in place, it gives the folder the same archive gets from a file of its own.
    let inside = archive::extract_entry(&outer, stored, &options, archive::Selection::All).unwrap();
    assert!(!inside.found_by_stat());
    assert_eq!(inside.archive(), outer.join(stored));
    let own = archive::extract_with(&alone, &options).unwrap();
    assert_eq!(inside.path(), own.path());
    for (name, data) in &files {
        assert_eq!(&fs::read(inside.path().join(name)).unwrap(), data, "{name}");
    }
    let second = archive::extract_entry(&outer, stored, &options, archive::Selection::All).unwrap();
    assert!(second.found_by_stat(), "the unchanged entry was read again");
    assert_eq!(second.path(), inside.path());

    // A compressed entry cannot be read in place: refused, naming it.
    let refused = archive::extract_entry(
        &outer,
        Path::new("resources/Deflated.fmu"),
        &options,
        archive::Selection::All,
    )
    .unwrap_err()
    .to_string();
    assert!(
        refused.contains("System.ssp/resources/Deflated.fmu") && refused.contains("compressed"),
        "{refused}"
    );

    // Another archive under the same path (a new inode) is read anew.
    let mut changed = files.clone();
    changed
        .iter_mut()
        .find(|(n, _)| n == "resources/data.txt")
        .unwrap()
        .1 = b"other".to_vec();
    let replacement = scratch.path().join("System.ssp.new");
    fs::write(&replacement, archive_of_archives(&stored_zip(&changed))).unwrap();
    fs::rename(&replacement, &outer).unwrap();
    let third = archive::extract_entry(&outer, stored, &options, archive::Selection::All).unwrap();
    assert!(!third.found_by_stat());
    assert_ne!(third.path(), inside.path());
    assert_eq!(
        fs::read(third.path().join("resources/data.txt")).unwrap(),
        b"other"
    );
}

/// A stored component spelt otherwise in its archive (`./resources/X.fmu`) is not looked up
/// again by another name: it is copied out, as a compressed one is.
#[test]
fn a_stored_archive_under_a_name_spelt_otherwise_is_copied_out() {
    use std::io::Write;
    let scratch = Scratch::new();
    let options = options(&scratch);
    let mut out = std::io::Cursor::new(Vec::new());
    let mut zip = zip::ZipWriter::new(&mut out);
    let stored = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .last_modified_time(zip::DateTime::default());
    zip.start_file("./resources/Odd.fmu", stored).unwrap();
    zip.write_all(&stored_zip(&[("a.txt".to_owned(), b"a".to_vec())]))
        .unwrap();
    zip.finish().unwrap();
    let outer = scratch.path().join("Odd.ssp");
    fs::write(&outer, out.into_inner()).unwrap();
    let ssp =
        archive::extract_selected(&outer, &options, archive::Selection::LeavingStoredFmus).unwrap();
    assert!(
        ssp.left_in_archive().is_empty(),
        "{:?}",
        ssp.left_in_archive()
    );
    assert!(ssp.path().join("resources/Odd.fmu").is_file());
}
