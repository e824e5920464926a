//! The validation canary: a deliberately invalid Vulkan call (test-only, honoured only with
//! validation on) must be reported, both when it is made and when the device it was made
//! on is destroyed, so that a run that claims validation cannot pass with the layer or the
//! teardown check silently off. One test, in a process of its own: the process-wide count
//! is what it measures.

use vkpick_engine::{validation_messages_total, Context, ContextDesc, InvalidCall};

fn context(call: InvalidCall) -> Context {
    let ctx = Context::new(&ContextDesc {
        validation: true,
        test_invalid_call: Some(call),
        ..ContextDesc::default()
    })
    .expect("a Vulkan device with the validation layer (lavapipe here)");
    assert!(ctx.validation_enabled());
    ctx
}

#[test]
fn invalid_calls_are_reported_when_made_and_at_teardown() {
    assert_eq!(validation_messages_total(), 0);

    let ctx = context(InvalidCall::Now);
    assert!(
        ctx.validation_messages() >= 1,
        "the invalid vkCreateBuffer was not reported"
    );
    drop(ctx);
    let after_start = validation_messages_total();
    assert!(after_start >= 1);

    let ctx = context(InvalidCall::AtTeardown);
    assert_eq!(
        ctx.validation_messages(),
        0,
        "a buffer left alive is only reported when the device goes"
    );
    drop(ctx);
    assert!(
        validation_messages_total() > after_start,
        "vkDestroyDevice did not report the buffer left alive"
    );
}
