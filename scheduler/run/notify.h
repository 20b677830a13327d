/* run/notify.h: webhook notifications: a JSON message {"text": "..."} posted to
 * a URL, as Slack and Mattermost incoming webhooks take it.  Delivery is
 * best effort: a failure is returned as one line for the caller to log, and
 * a request never takes more than GP_NOTIFY_SECONDS. */
#ifndef GP_NOTIFY_H
#define GP_NOTIFY_H

#include <stddef.h>

#define GP_NOTIFY_SECONDS 10L

/* Posts {"text": text} to url.  Returns 0 when the server answered 2xx, else
 * -1 with one line in err. */
int gp_notify_post(const char *url, const char *text, char *err, size_t errlen);

#endif
