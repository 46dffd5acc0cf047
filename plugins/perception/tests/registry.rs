//! The perception plugins by name: the registry builds `oracle` and `onnx`, refuses
//! unknown keys (in the `fusion` table too) and names a missing model file.

use garvey_core::plugin::{PluginRegistry, PluginSettings};

#[test]
fn the_registry_builds_the_oracle_and_refuses_unknown_keys() {
    let mut registry = PluginRegistry::new();
    garvey_perception::register(&mut registry);
    assert_eq!(registry.known("perception"), ["onnx", "oracle"]);
    let mut s = PluginSettings::empty("perception", "oracle");
    s.table.insert("miss_rate".into(), toml::Value::Float(0.1));
    let mut fusion = toml::Table::new();
    fusion.insert("stale_after_s".into(), toml::Value::Float(2.0));
    s.table
        .insert("fusion".into(), toml::Value::Table(fusion.clone()));
    assert!(registry.build(&s).is_ok());
    fusion.insert("stale_afetr_s".into(), toml::Value::Float(2.0));
    s.table.insert("fusion".into(), toml::Value::Table(fusion));
    let err = registry.build(&s).err().unwrap().to_string();
    assert!(err.contains("stale_afetr_s"), "{err}");
    let mut s = PluginSettings::empty("perception", "oracle");
    s.table.insert("mis_rate".into(), toml::Value::Float(0.1));
    let err = registry.build(&s).err().unwrap().to_string();
    assert!(err.contains("mis_rate"), "{err}");
    let mut s = PluginSettings::empty("perception", "onnx");
    s.table.insert(
        "detector_model".into(),
        toml::Value::String("/nonexistent/det.onnx".into()),
    );
    let err = registry.build(&s).err().unwrap().to_string();
    assert!(err.contains("/nonexistent/det.onnx"), "{err}");
}
