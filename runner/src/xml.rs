//! What the runner reads from a `modelDescription.xml` before (or instead of)
//! parsing it whole: the loader its `fmiVersion`, `runner cache list` its `modelName`.

/// An attribute of the root element (such as `fmiVersion`), if it has one.
pub(crate) fn root_attribute(xml: &str, name: &str) -> Option<String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    loop {
        match reader.read_event().ok()? {
            Event::Start(e) | Event::Empty(e) => {
                let attr = e.try_get_attribute(name).ok()??;
                return Some(attr.value.into_owned());
            }
            Event::Eof => return None,
            _ => {}
        }
    }
}
