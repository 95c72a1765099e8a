//! Fuzz target: `modelDescription.xml` text from any FMU, read by `fmi2_md::ModelDescription::from_xml`.
//! Invariants: reading, the FMI rule checks (`rules::check`) and the lookups importers make on a
//! parsed description never panic, and a parsed description written back (`to_xml`, what the
//! export kit puts in our archives) reads again and writes the same text.
#![no_main]

use fmi2_md::ModelDescription;
use libfuzzer_sys::fuzz_target;

/// Lookups per variable are linear scans; bounding them keeps one input fast.
const LOOKED_UP: usize = 64;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(md) = ModelDescription::from_xml(text) else {
        return;
    };
    let _ = fmi2_md::rules::check(&md);
    let _ = md.code_pairs();
    let _ = md.cs_identifier();
    for v in md.variables().iter().take(LOOKED_UP) {
        let _ = md.aliases_of(&v.name);
        let _ = md.code_pair_of(&v.name);
        let _ = v.unit(&md);
        let _ = v.base_type().map(|b| b.namespace());
    }
    round_trip(&md);
});

/// Written back, the description reads again and writes the same text (NaN attributes make
/// `PartialEq` useless, so the text is compared).
fn round_trip(md: &ModelDescription) {
    let xml = md
        .to_xml()
        .unwrap_or_else(|e| panic!("a parsed description does not write: {e}\n{md:?}"));
    let again = ModelDescription::from_xml(&xml)
        .unwrap_or_else(|e| panic!("the written description does not read: {e}\n{xml}"));
    let xml2 = again.to_xml().expect("it wrote once");
    assert_eq!(xml, xml2, "writing the read-back description changed it");
}
