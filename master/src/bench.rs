pub fn bench(_args: &[String]) -> crate::error::Result<()> {
    Ok(())
}
