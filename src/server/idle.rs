//! An idle timeout on a connection's reads and writes: a read or a write
//! that stays pending for the whole timeout fails with `TimedOut`.
//!
//! The timer is lazy. A wait starts the timer at `now + timeout`, and a
//! completed read or write only marks the wait over; the timer is not
//! touched. The next wait moves the deadline later, which tokio's timer
//! takes without re-inserting the entry into its wheel. (tokio-io-timeout,
//! used before, reset the timer to *now* after each read, so every request
//! re-registered the entry and woke the connection once more for nothing.)

use std::io;
use std::pin::Pin;
use std::task::{Context, Poll, ready};
use std::time::Duration;

use pin_project_lite::pin_project;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::time::{Instant, Sleep, sleep_until};

pin_project! {
    /// One direction's timer: armed while a read (or a write) waits.
    #[derive(Debug)]
    struct Wait {
        timeout: Duration,
        waiting: bool,
        #[pin]
        timer: Sleep,
    }
}

impl Wait {
    fn new(timeout: Duration) -> Self {
        Wait {
            timeout,
            waiting: false,
            timer: sleep_until(Instant::now() + timeout),
        }
    }

    /// Passes `poll`'s answer on, arming the timer when it is pending and
    /// failing with `TimedOut` once it has been pending for the timeout.
    fn guard<T>(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        poll: Poll<io::Result<T>>,
    ) -> Poll<io::Result<T>> {
        let mut this = self.project();
        if poll.is_ready() {
            *this.waiting = false;
            return poll;
        }
        if !*this.waiting {
            *this.waiting = true;
            this.timer.as_mut().reset(Instant::now() + *this.timeout);
        }
        ready!(this.timer.poll(cx));
        *this.waiting = false;
        Poll::Ready(Err(io::ErrorKind::TimedOut.into()))
    }
}

pin_project! {
    /// `io` with an idle timeout on its reads and on its writes.
    #[derive(Debug)]
    pub struct IdleTimeout<S> {
        #[pin]
        io: S,
        #[pin]
        read: Wait,
        #[pin]
        write: Wait,
    }
}

impl<S> IdleTimeout<S> {
    pub fn new(io: S, timeout: Duration) -> Self {
        IdleTimeout {
            io,
            read: Wait::new(timeout),
            write: Wait::new(timeout),
        }
    }
}

impl<S: AsyncRead> AsyncRead for IdleTimeout<S> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.project();
        let poll = this.io.poll_read(cx, buf);
        this.read.guard(cx, poll)
    }
}

impl<S: AsyncWrite> AsyncWrite for IdleTimeout<S> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.project();
        let poll = this.io.poll_write(cx, buf);
        this.write.guard(cx, poll)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.project();
        let poll = this.io.poll_write_vectored(cx, bufs);
        this.write.guard(cx, poll)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.project();
        let poll = this.io.poll_flush(cx);
        this.write.guard(cx, poll)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.project();
        let poll = this.io.poll_shutdown(cx);
        this.write.guard(cx, poll)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt, duplex};

    #[tokio::test(start_paused = true)]
    async fn a_read_that_waits_the_whole_timeout_fails() {
        let (_peer, io) = duplex(64);
        let mut io = Box::pin(IdleTimeout::new(io, Duration::from_secs(5)));
        let started = Instant::now();
        let err = io.read(&mut [0; 8]).await.unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::TimedOut);
        assert_eq!(started.elapsed(), Duration::from_secs(5));
    }

    #[tokio::test(start_paused = true)]
    async fn each_wait_has_the_whole_timeout_however_long_the_connection() {
        let (mut peer, io) = duplex(64);
        let mut io = Box::pin(IdleTimeout::new(io, Duration::from_secs(5)));
        // reads 4 s apart: each within the timeout, the whole past it
        let mut buf = [0; 8];
        for _ in 0..4 {
            let writer = async {
                tokio::time::sleep(Duration::from_secs(4)).await;
                peer.write_all(b"x").await.unwrap();
            };
            let (read, ()) = tokio::join!(io.read(&mut buf), writer);
            assert_eq!(read.unwrap(), 1);
        }
        // a wait that starts after a long busy spell still gets all 5 s
        tokio::time::sleep(Duration::from_secs(7)).await;
        let started = Instant::now();
        let err = io.read(&mut [0; 8]).await.unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::TimedOut);
        assert_eq!(started.elapsed(), Duration::from_secs(5));
    }

    #[tokio::test(start_paused = true)]
    async fn a_write_the_peer_never_reads_fails() {
        let (_peer, io) = duplex(4);
        let mut io = Box::pin(IdleTimeout::new(io, Duration::from_secs(5)));
        let err = io.write_all(&[0; 64]).await.unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::TimedOut);
    }
}
